# The paper's setting: gains k1..k4 and reference as printed (not its V_max = 10 m/s, W_max =
# 5 rad/s: the command envelope's limits, docs/theory.md); the controller knows the robot
# exactly (nominal = true), no friction, no disturbance; motors give 20 N m per wheel.
# Robot parameters and the initial condition are ours (the paper gives none): see docs/theory.md.
# Every parameter is under /** (a name means the same in every node that declares it): a
# `-p name:=value` given after --params-file then wins, where a section named after a node
# would beat it. One node's own value: `-p plant_simulator:mass:=60.0` after the file
# (docs/usage.md#parameters).
/**:
  ros__parameters:
    # every node
    time_mode: lockstep
    control_rate_hz: 100.0
    # reference_cart
    shape: circle
    v_r: 0.5
    w_r: 0.125
    initial_pose_r: [0.0, 0.0, 0.0]
    # kinematic_commander
    k1: 10.0
    k2: 8.0
    k3: 20.0
    reference_accel_required: true
    # dynamic_controller
    controller: robust_adaptive
    nominal:
      mass: 50.0
      inertia: 6.0
      com_offset: 0.1
    k4: [60.0, 60.0]
    # dynamic_controller and plant_simulator: the motors (per wheel)
    wheel_torque_limit: 20.0   # N m
    # plant_simulator
    mass: 50.0
    inertia: 6.0
    com_offset: 0.1
    wheel_radius: 0.165
    wheel_separation: 0.56
    physics_rate_hz: 1000.0
    initial_pose: [-0.5, -0.5, 0.0]
    initial_twist: [0.0, 0.0]
