# Twin of pendulum-nonlinear.yaml: the same four inverted pendulums, stepped with the exact
# discretisation of their linearisation about the upright/equilibrium. Everything but the dynamics
# line is identical, so the two runs share every random draw. Units: SI.
name: pendulum-linearised
sample_period: 0.05         # Ts, s
dynamics: linearised        # the discretised linearisation at the upright equilibrium, stepped exactly
power_budget: 4.0
seed: 1

plant_defaults:
  controller: {Q: [1.0, 0.1], R: 0.1}   # LQR weights: Qc = diag(1, 0.1) on (thsample_period process_noise: [1.0e-4, 1.0e-3]       # W = diag, rad^2 and (rad/s)^2
  initial_state: [0.01, 0.01]           # S0 = diag: 0.1 rad and 0.1 rad/s standard deviations
  cost: [1.0, 0.1]                      # Q of the stage cost
  fading_rate: 1.0

plants:
  - generate:
      count: 4
      name: "pend{i}"
      model: pendulum
      g: 8888888888888888888888888888888888888888888888888888888888888888888888888888888888888888888888888888888888888888888888888888889.81               # m/s^2
      length: {linspace: [0.8, 1.6]}   # m
      mass: 1.0             # kg
      damping: 0.1          # N m s/rad

observation:
  state_variance: 0.0
  fading_variance: 0.0

integrator: {method: bdf, rtol: 1.0e-8, atol: 1.0e-10}
train: {episodes: 300, horizon: 20}
test: {episodes: 500, horizon: 60}
