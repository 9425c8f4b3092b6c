# The paper's experiment 2 over Gauss-Markov fading (scenarios/gauss-markov.yaml, rho = 0.9) with
# outdated channel state information: the access point observes each plant's fading one sample
# period late (observation.fading_delay: 1), with the same observation noise, while the packets
# see the current fading. Consecutive fading powers have correlation rho^2 = 0.81, so the late
# observation still predicts the current fading; with i.i.d. fading it would carry nothing.
# docs/channel-models.md, "Outdated fading observations".
name: outdated-fading
sample_period: 0.1          # Ts, s
dynamics: linear            # linear | nonlinear | linearised
power_budget: 3.0           # p_max, sum of the powers at each sample instant
seed: 1

plant_defaults:             # every plant gets these unless it says otherwise
  controller: {Q: 1.0, R: 0.1}   # discrete LQR weights Qc, Rc
  process_noise: 1.0        # W, covariance of w_k added at each sample instant
  initial_state: 1.0        # S0: x_0 ~ N(x*, S0)
  cost: 1.0                 # Q of the stage cost (x - x*)' Q (x - x*)
  fading_rate: 1.0          # lambda: h ~ Exp(lambda)

plants:
  - generate:
      count: 10
      name: "p{i}"          # p1 .. p10
      model: scalar         # dx/dt = alpha x + beta u
      alpha: {linspace: [0.5, 2.0]}   # 1/s
      beta: 1.0

observation:
  state_variance: 0.4       # x_obs = x + v_x, v_x ~ N(0, 0.4)
  fading_variance: 0.4      # h_obs = h(t - 1) + v_h, v_h ~ N(0, 0.4)
  controller_uses_observation: false
  fading_delay: 1           # the observed fading is one sample period old (0: the current one)

loss_action: operating-point   # a lost packet applies u* (the paper); or hold
discount: 0.95              # gamma of the training cost
train: {episodes: 300, horizon: 10}
test: {episodes: 2000, horizon: 40}
channel:
  fading:
    model: gauss-markov     # iid-exponential (the paper) | gauss-markov
    correlation: 0.9        # rho in [0, 1): a number, or a list with one per plant
learner:                    # the tuned learner of the paper's experiment 2 (as paper-noisy.yaml)
  episodes: 300
  policy: {architecture: per-plant, hidden: [32, 32]}
