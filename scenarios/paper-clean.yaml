# The paper's experiment 1 (Lima, Eisen, Gatsis and Ribeiro, Sec. IV): 15 unstable scalar plants
# share a power budget of 6 over Exp(1) fading; the access point sees states and fading exactly.
name: paper-clean
sample_period: 0.1          # Ts, s
dynamics: linear            # linear | nonlinear | linearised
power_budget: 6.0           # p_max, sum of the powers at each sample instant
seed: 1

plant_defaults:             # every plant gets these unless it says otherwise
  controller: {Q: 1.0, R: 0.1}   # discrete LQR weights Qc, Rc
  process_noise: 1.0        # W, covariance of w_k added at each sample instant
  initial_state: 1.0        # S0: x_0 ~ N(x*, S0)
  cost: 1.0                 # Q of the stage cost (x - x*)' Q (x - x*)
  fading_rate: 1.0          # lambda: h ~ Exp(lambda)

plants:
  - generate:
      count: 15
      name: "p{i}"          # p1 .. p15
      model: scalar         # dx/dt = alpha x + beta u
      alpha: {linspace: [0.5, 2.0]}   # 1/s
      beta: 1.0

observation:
  state_variance: 0.0       # exact states
  fading_variance: 0.0      # exact fading
  controller_uses_observation: false

loss_action: operating-point   # a lost packet applies u* (the paper); or hold
discount: 0.95              # gamma of the training cost
train: {episodes: 1000, horizon: 5}
test: {episodes: 2000, horizon: 30}

# Tuned learner for this experiment (wcs train / reproduce; `--preset paper` ignores it): the
# per-plant shared network on 300 episodes per iteration, its logits water-filled on the observed
# fading (the water-fill head) and its state features logarithmic, a narrower exploration and
# scaled-cost returns; see docs/reproducing-the-paper.md.
learner:
  episodes: 300
  exploration_std: [1.0, 0.1]
  returns: scaled-cost
  policy: {architecture: per-plant, hidden: [32, 32], head: water-fill, log_state: true}
