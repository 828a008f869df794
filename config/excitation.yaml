# Excitation for identification: the uncertain plant (mass and inertia +30 %, friction, a
# sinusoidal disturbance plus noise) driven along a multi-sine in v_r and w_r (both signs of
# v and w, speed changes and turning) for two periods: record it, then `identify` the model.
#
# Every parameter is under /** (a name means the same in every node that declares it), so
# that a `-p name:=value` given after --params-file wins (docs/usage.md#parameters).
# The file sets only what differs from the defaults (docs/parameters.md).
/**:
  ros__parameters:
    # reference_cart
    shape: excitation
    v_r: 0.0                   # m/s, mean speed: 0 closes the path after each period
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
    duration_s: 120.0
