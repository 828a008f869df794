# Gains tuned by `tune` for uncertain.yaml (seed 1, 40 trials, 128 plants, 20 s):
# minimises Q95 of vel_err_rms_steady over the plants of the ranges.
# Held-out (500 plants, seed 1001): p95 0.01321 -> 0.008849, worst 0.01628 -> 0.0103.
# Give it after the scenario: --params-file scenario.yaml --params-file this.yaml
# dynamic_controller: k4, gamma, sigma, eps
/**:
  ros__parameters:
    k4: [53.33, 407.9]
    gamma: [21400.0, 21400.0, 21400.0, 21400.0]
    sigma: 5.981e-06
    eps: 0.1423
