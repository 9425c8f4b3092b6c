# The paper's experiment 2 (Lima, Eisen, Gatsis and Ribeiro, Sec. IV): 10 unstable scalar plants
# share a power budget of 3 over Exp(1) fading; the access point sees states and fading through
# Gaussian noise of variance 0.4. Constants as pinned down in docs/model.md. Units: SI.
name: paper-noisy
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
  fading_variance: 0.4      # h_obs = h + v_h, v_h ~ N(0, 0.4)
  controller_uses_observation: false

loss_action: operating-point   # a lost packet applies u* (the paper); or hold
discount: 0.95              # gamma of the training cost
train: {episodes: 300, horizon: 10}
test: {episodes: 2000, horizon: 40}
learner:                    # the tuned learner of this experiment (wcs train / reproduce)
  episodes: 300
  baseline: paired
  policy: {architecture: per-plant, hidden: [32, 32]}
# `--preset paper` ignores the section. The per-plant shared network, as for paper-clean, on
# paired rollouts (pairs of episodes on common random numbers, each one's baseline the other's
# return): 0.87-0.91 of myopic-optimal's cost for training seeds 1-5 (0.88-0.92 with the batch
# baseline), where the central network is 1.06-1.08; see docs/reproducing-the-paper.md.
