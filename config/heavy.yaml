# Heavy: a 300 kg platform (1.2 m x 0.8 m, 0.2 m wheels), torque-limited at 150 N m per wheel.
# The plant is 30 % off the nominal model (mass and inertia), with friction, a sinusoidal
# disturbance and noise. K4 scaled to its inertia (K4 / Mbar of a few 1/s).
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
    # dynamic_controller
    nominal:
      mass: 300.0
      inertia: 52.0
      com_offset: 0.15
      wheel_radius: 0.2
      wheel_separation: 0.7
    k4: [1200.0, 200.0]
    mu_max: [5000.0, 5000.0, 5000.0, 5000.0]
    # dynamic_controller and plant_simulator: the motors (per wheel)
    wheel_torque_limit: 150.0   # N m
    # plant_simulator
    mass: 390.0
    inertia: 67.6
    com_offset: 0.15
    wheel_radius: 0.2
    wheel_separation: 0.7
    # the robot as a MuJoCo body (engine: mujoco): wheels of 2 % of the mass each
    wheel_mass: 7.8
    com_height: 0.3
    friction:
      viscous: [30.0, 6.0]
      coulomb: [60.0, 12.0]
    disturbance:
      amplitude: [120.0, 20.0]
      frequency_hz: 0.2
      noise_bound: [30.0, 6.0]
      seed: 1
    initial_pose: [-0.5, -0.5, 0.0]
