# The paper's setting: gains k1..k4, limits and reference as printed; the controller knows the
# robot exactly (nominal = true), no friction, no disturbance; motors give 20 N m per wheel.
# Robot parameters and the initial condition are ours (the paper gives none): see docs/theory.md.
/**:
  ros__parameters:
    time_mode: lockstep
    control_rate_hz: 100.0

reference_cart:
  ros__parameters:
    shape: circle
    v_r: 0.5
    w_r: 0.125
    initial_pose: [0.0, 0.0, 0.0]

kinematic_commander:
  ros__parameters:
    k1: 10.0
    k2: 8.0
    k3: 20.0
    v_max: 10.0
    w_max: 5.0
    reference_accel_required: true

dynamic_controller:
  ros__parameters:
    controller: robust_adaptive
    wheel_torque_limit: 20.0   # N m per wheel, as the plant's motors
    nominal:
      mass: 50.0
      inertia: 6.0
      com_offset: 0.1
    k4: [60.0, 60.0]

plant_simulator:
  ros__parameters:
    wheel_torque_limit: 20.0
    mass: 50.0
    inertia: 6.0
    com_offset: 0.1
    wheel_radius: 0.165
    half_axle_length: 0.28
    physics_rate_hz: 1000.0
    initial_pose: [-0.5, -0.5, 0.0]
    initial_twist: [0.0, 0.0]
