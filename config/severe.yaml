# Severe: mass and inertia +100 %, friction, a step disturbance at 20 s, wheel torques <= 20 N m.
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
    reference_accel_required: true

dynamic_controller:
  ros__parameters:
    controller: robust_adaptive
    wheel_torque_limit: 20.0   # N m per wheel, as the plant's motors
    nominal:
      mass: 50.0
      inertia: 6.0
      com_offset: 0.1

plant_simulator:
  ros__parameters:
    mass: 100.0
    inertia: 12.0
    com_offset: 0.1
    friction:
      viscous: [10.0, 2.0]
      coulomb: [20.0, 4.0]
    disturbance:
      step: [40.0, 6.0]
      step_time_s: 20.0
    wheel_torque_limit: 20.0
    initial_pose: [-0.5, -0.5, 0.0]
