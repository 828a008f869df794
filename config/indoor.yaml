# Indoor: a TurtleBot-class robot (about a TurtleBot3 Burger: 1 kg, wheels of 33 mm radius,
# 160 mm apart, Dynamixel-class motors). The plant is 30 % off the nominal model (mass and
# inertia), with friction, a sinusoidal disturbance and noise; the wheel torque is limited.
# Its own reference (a 0.5 m circle at 0.15 m/s) and gains: K4 scaled to its inertia
# (K4 / Mbar of a few 1/s), lateral gains for its small speed.
#
# Every parameter is under /** (a name means the same in every node that declares it): a
# `-p name:=value` given after --params-file then wins, where a section named after a node
# would beat it. One node's own value: `-p plant_simulator:mass:=60.0` after the file
# (docs/usage.md#parameters).
# The file sets only what differs from the defaults (docs/parameters.md).
/**:
  ros__parameters:
    # reference_cart
    v_r: 0.15
    w_r: 0.3
    # kinematic_commander
    k1: 5.0
    k2: 40.0
    linear:
      x:
        max_velocity: 0.22
    angular:
      z:
        max_velocity: 2.84
    reference_accel_required: true
    # dynamic_controller
    nominal:
      mass: 1.0
      inertia: 0.01
      com_offset: 0.02
      wheel_radius: 0.033
      wheel_separation: 0.16
    k4: [5.0, 0.05]
    mu_max: [20.0, 20.0, 20.0, 20.0]
    # dynamic_controller and plant_simulator: the motors (per wheel)
    wheel_torque_limit: 0.3   # N m
    # plant_simulator
    mass: 1.3
    inertia: 0.013
    com_offset: 0.02
    wheel_radius: 0.033
    wheel_separation: 0.16
    # the robot as a MuJoCo body (engine: mujoco): TurtleBot3-sized wheels and height
    wheel_mass: 0.026
    wheel_width: 0.018
    com_height: 0.07
    friction:
      viscous: [0.5, 0.005]
      coulomb: [0.2, 0.005]
    disturbance:
      amplitude: [0.4, 0.006]
      frequency_hz: 0.2
      noise_bound: [0.1, 0.002]
      seed: 1
    initial_pose: [-0.1, -0.1, 0.0]
