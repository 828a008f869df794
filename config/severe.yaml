# Severe: mass and inertia +100 %, friction, a step disturbance at 20 s, wheel torques <= 20 N m.
#
# Every parameter is under /** (a name means the same in every node that declares it): a
# `-p name:=value` given after --params-file then wins, where a section named after a node
# would beat it. One node's own value: `-p plant_simulator:mass:=60.0` after the file
# (docs/usage.md#parameters).
# The file sets only what differs from the defaults (docs/parameters.md).
/**:
  ros__parameters:
    # kinematic_commander
    reference_accel_required: true
    # dynamic_controller and plant_simulator: the motors (per wheel)
    wheel_torque_limit: 20.0   # N m
    # plant_simulator
    mass: 100.0
    inertia: 12.0
    friction:
      viscous: [10.0, 2.0]
      coulomb: [20.0, 4.0]
    disturbance:
      step: [40.0, 6.0]
      step_time_s: 20.0
    initial_pose: [-0.5, -0.5, 0.0]
