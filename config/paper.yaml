# The paper's setting: its gains k1..k4 and reference as printed, which are the defaults
# (not its V_max = 10 m/s, W_max = 5 rad/s: the command envelope's limits, docs/theory.md);
# the controller knows the robot exactly (nominal = true, the default robot), no friction, no
# disturbance; motors give 20 N m per wheel.
# Robot parameters and the initial condition are ours (the paper gives none): see docs/theory.md.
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
    initial_pose: [-0.5, -0.5, 0.0]
