# The uncertain plant parameters of a study (montecarlo --ranges, tune --ranges): each
# plant_simulator parameter listed is drawn per plant uniformly in [low, high] (one range per
# component of a two-component parameter: force channel, yaw channel); every other plant
# parameter keeps the base scenario's value, and every plant gets its own noise seed.
# These are the Monte Carlo's ranges (montecarlo.RANGES) for the robot of uncertain.yaml
# (nominal m_o = 50 kg, I_o = 6 kg m^2): mass and inertia from -20 % to +100 %.
ranges:
  mass: [40.0, 100.0]                      # kg
  inertia: [4.8, 12.0]                     # kg m^2
  friction.viscous: [[0.0, 10.0], [0.0, 2.0]]      # N s/m, N m s
  friction.coulomb: [[0.0, 20.0], [0.0, 4.0]]      # N, N m
  disturbance.constant: [[-20.0, 20.0], [-3.0, 3.0]]   # N, N m
  disturbance.amplitude: [[0.0, 30.0], [0.0, 5.0]]     # N, N m
  disturbance.frequency_hz: [0.05, 0.5]    # Hz
  disturbance.noise_bound: [[0.0, 5.0], [0.0, 1.0]]    # N, N m
