# Driving backwards: the circle of uncertain.yaml with v_r = -0.5 m/s, on the same plant
# (+30 % mass and inertia, friction, disturbance, 20 N m motors). Needs the reversible
# kinematic law (kinematic_law: reversible, the default): the printed eq. 9 diverges here.
#
# Every parameter is under /** (a name means the same in every node that declares it): a
# `-p name:=value` given after --params-file then wins, where a section named after a node
# would beat it. One node's own value: `-p plant_simulator:mass:=60.0` after the file
# (docs/usage.md#parameters).
# The file sets only what differs from the defaults (docs/parameters.md).
/**:
  ros__parameters:
    # reference_cart
    v_r: -0.5
    # kinematic_commander
    reference_accel_required: true
    # dynamic_controller and plant_simulator: the motors (per wheel)
    wheel_torque_limit: 20.0   # N m
    # plant_simulator
    mass: 65.0
    inertia: 7.8
    friction:
      viscous: [5.0, 1.0]
      coulomb: [10.0, 2.0]
    disturbance:
      amplitude: [20.0, 3.0]
      frequency_hz: 0.2
      noise_bound: [5.0, 1.0]
      seed: 1
    initial_pose: [-0.5, -0.5, 0.0]
