# A three-point turn from waypoints: forward 3 m, backwards to the left, forward out the other
# way (segment_directions 1, -1, 1), at 0.5 m/s, turning in place at 0.5 rad/s between the
# segments, on the plant of uncertain.yaml, started on the path. About 22 s long: run 30 s.
#
# Every parameter is under /** (a name means the same in every node that declares it): a
# `-p name:=value` given after --params-file then wins, where a section named after a node
# would beat it. One node's own value: `-p plant_simulator:mass:=60.0` after the file
# (docs/usage.md#parameters).
# The file sets only what differs from the defaults (docs/parameters.md).
/**:
  ros__parameters:
    # reference_cart
    shape: waypoints
    waypoints: [0.0, 0.0, 3.0, 0.0, 1.5, 1.2, -1.5, 1.2]
    segment_directions: [1.0, -1.0, 1.0]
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
    initial_pose: [0.0, 0.0, 0.0]
