# The exact-reference instance (issue 17, docs/optimality.md): two unstable scalar plants share a
# power budget of 0.6 over Exp(1) fading that the access point observes exactly, as it observes
# the states. Small enough for the dynamic program (`wcs dp scenarios/dp2.yaml`) to give the
# optimum with a bound on its numerical error. Units: SI.
name: dp2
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
      count: 2
      name: "p{i}"          # p1, p2
      model: scalar         # dx/dt = alpha x + beta u
      alpha: {linspace: [0.5, 2.0]}   # 1/s
      beta: 1.0

observation:
  state_variance: 0.0       # exact observations of the states
  fading_variance: 0.0      # and of the fading
  controller_uses_observation: false

loss_action: operating-point   # a lost packet applies u* = 0
discount: 0.95              # gamma of the training cost
train: {episodes: 300, horizon: 10}
test: {episodes: 2000, horizon: 40}

# The learner for this instance (wcs train; `--preset paper` ignores it): the tuned defaults with
# scaled-cost returns (1.0-6.9% cheaper than the default log-cost returns for each of 5 training
# seeds), the time input (the optimal policy of this finite horizon is time-varying), the log of
# the fading as input (the choice between the plants turns on the ratio of their channels),
# training initial states up to 50 times the test's scale and a final exploration std of 0.2;
# see docs/optimality.md, "Learned policies and the optimum".
learner:
  returns: scaled-cost
  initial_scale: [0.5, 50]
  exploration_std: [2.0, 0.2]
  policy:
    time_input: true
    log_fading: true
