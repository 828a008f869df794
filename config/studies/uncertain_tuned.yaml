# Gains tuned by `tune` for uncertain.yaml (seed 1, 40 trials, 128 plants, 20 s):
# minimises Q95 of vel_err_rms_steady over the plants of the ranges.
# Held-out (500 plants, seed 1001): p95 0.01246 -> 0.008118, worst 0.01565 -> 0.009822.
# Give it after the scenario: --params-file scenario.yaml --params-file this.yaml
/**:
  ros__parameters:
    # dynamic_controller
    k4: [360.0, 346.9]
    gamma: [92360.0, 92360.0, 92360.0, 92360.0]
    sigma: 1.305e-06
    eps: 0.1302
