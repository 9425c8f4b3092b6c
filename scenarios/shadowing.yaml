# The paper's experiment 2 with large-scale gains: each plant sits at its own distance from the
# access point (path loss max(d, 1)^-alpha) and sees log-normal shadowing of 4 dB, drawn once per
# episode, on top of Exp(1) fading: h = a_i s_i f. docs/channel-models.md.
name: shadowing
sample_period: 0.1          # Ts, s
dynamics: linear            # linear | nonlinear | linearised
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
  fading_variance: 0.4      # h_obs = h + v_h, v_h ~ N(0, 0.4)
  controller_uses_observation: false

loss_action: operating-point   # a lost packet applies u* (the paper); or hold
discount: 0.95              # gamma of the training cost
train: {episodes: 300, horizon: 10}
test: {episodes: 2000, horizon: 40}
power_budget: 6.0
channel:
  fading:
    model: iid-exponential
    shadowing_db: 4          # sigma of 10 log10 s, s ~ log-normal per (plant, episode)
    distance: [1, 1, 1.2, 1.2, 1.4, 1.4, 1.6, 1.6, 1.8, 1.8]   # d_i, in reference distances
    path_loss_exponent: 2    # alpha
