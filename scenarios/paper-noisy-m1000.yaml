# paper-noisy (the paper's experiment 2) scaled to 1000 plants: the same per-plant budget 0.3, alphas
# over the same range [0.5, 2.0], the same noise. For the transfer of a deep-set policy trained at
# m = 10 (docs/training.md, "Transfer across m"); 2000 test episodes. Units: SI.
name: paper-noisy-m1000
sample_period: 0.1          # Ts, s
dynamics: linear            # linear | nonlinear | linearised
power_budget: 300.0          # p_max = 0.3 per plant, as in paper-noisy
seed: 1

plant_defaults:             # every plant gets these unless it says otherwise
  controller: {Q: 1.0, R: 0.1}   # discrete LQR weights Qc, Rc
  process_noise: 1.0        # W, covariance of w_k added at each sample instant
  initial_state: 1.0        # S0: x_0 ~ N(x*, S0)
  cost: 1.0                 # Q of the stage cost (x - x*)' Q (x - x*)
  fading_rate: 1.0          # lambda: h ~ Exp(lambda)

plants:
  - generate:
      count: 1000
      name: "p{i}"          # p1 .. p1000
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
