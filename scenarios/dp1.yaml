# One plant of dp2 (alpha = 2.0) alone with the whole budget: the allocation has no choice, so the
# optimum is the closed-loop cost with Bernoulli(E[1 - exp(-h p_max)]) packets, known in closed
# form; the check of the dynamic program `wcs dp` (docs/optimality.md). Units: SI.
name: dp1
sample_period: 0.1          # Ts, s
dynamics: linear
power_budget: 0.6           # p_max, sum of the powers at each sample instant
seed: 1

plant_defaults:
  controller: {Q: 1.0, R: 0.1}   # discrete LQR weights Qc, Rc
  process_noise: 1.0        # W
  initial_state: 1.0        # S0: x_0 ~ N(0, 1)
  cost: 1.0                 # Q of the stage cost x' Q x
  fading_rate: 1.0          # h ~ Exp(1)

plants:
  - generate:
      count: 1
      name: "p{i}"          # p1
      model: scalar         # dx/dt = alpha x + beta u
      alpha: 2.0               # 1/s
      beta: 1.0

observation:
  state_variance: 0.0       # exact observations of the states
  fading_variance: 0.0      # and of the fading
  controller_uses_observation: false

loss_action: operating-point   # a lost packet applies u* = 0
discount: 0.95              # gamma of the training cost
train: {episodes: 300, horizon: 10}
test: {episodes: 2000, horizon: 40}
