# The controllers act on noisy observations through a steady-state Kalman filter (docs/model.md,
# "Estimator"): the paper's experiment 2 (paper-noisy.yaml) with controller_uses_observation on,
# near-deadbeat controllers (Rc = 0.001) and power enough that most packets arrive. Each plant's
# filter predicts with the input it applied (the controller learns whether its packet arrived)
# and corrects with x_obs = x + v, v ~ N(0, 0.4). Compare with the raw observation on common
# random numbers (control-aware, 2000 episodes: 685.6 with the filter, 702.8 without):
#   wcs simulate scenarios/kalman-estimator.yaml --set observation.estimator=none
# With the paper's Rc = 0.1 and budget 3 the filter raises the cost instead (docs/model.md):
#   wcs simulate scenarios/kalman-estimator.yaml --set plant_defaults.controller.R=0.1 --set power_budget=3
name: kalman-estimator
sample_period: 0.1
dynamics: linear
power_budget: 30.0        # p = 3 per plant under equal: P(arrival) = 3/4
seed: 1

plant_defaults:
  controller: {Q: 1.0, R: 0.001}   # near deadbeat: the LQR nearly minimises x'Qx
  process_noise: 1.0
  initial_state: 1.0
  cost: 1.0
  fading_rate: 1.0

plants:
  - generate:
      count: 10
      name: "p{i}"
      model: scalar
      alpha: {linspace: [0.5, 2.0]}
      beta: 1.0

observation:
  state_variance: 0.4
  fading_variance: 0.4
  controller_uses_observation: true
  estimator: kalman         # none | kalman

loss_action: operating-point
discount: 0.95
train: {episodes: 300, horizon: 10}
test: {episodes: 2000, horizon: 40}
