# Gains tuned by `tune` for uncertain.yaml (seed 1, 40 trials, 64 plants, 20 s):
# minimises Q95 of vel_err_rms_steady over the plants of the ranges.
# Held-out (500 plants, seed 1001): p95 0.01246 -> 0.008388, worst 0.01565 -> 0.06155.
# Give it after the scenario: --params-file scenario.yaml --params-file this.yaml
/**:
  ros__parameters:
    # dynamic_controller
    k4: [293.4, 378.1]
    gamma: [19600.0, 19600.0, 19600.0, 19600.0]
    sigma: 2.617e-06
    eps: 0.002566
