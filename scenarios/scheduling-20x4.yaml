# Scheduling (docs/scheduling.md): 20 unstable scalar plants share 4 orthogonal channels, so at
# each sample instant at most 4 of them transmit, and a power budget of 8 over Exp(1) fading.
# Compare the scheduling baselines with
#   wcs simulate scenarios/scheduling-20x4.yaml --policy round-robin,largest-x-first,max-weight
name: scheduling-20x4
sample_period: 0.1          # Ts, s
dynamics: linear
power_budget: 8.0           # p_max, shared by the (at most 4) plants that transmit
seed: 1

channel:
  channels: 4               # N orthogonal channels: at most 4 plants get power per instant

plant_defaults:
  controller: {Q: 1.0, R: 0.1}
  process_noise: 1.0
  initial_state: 1.0
  cost: 1.0
  fading_rate: 1.0          # equal Exp(1) fading

plants:
  - generate:
      count: 20
      name: "p{i}"          # p1 .. p20
      model: scalar         # dx/dt = alpha x + beta u
      alpha: {linspace: [0.1, 1.0]}   # 1/s
      beta: 1.0

observation:
  state_variance: 0.0
  fading_variance: 0.0

discount: 0.95
train: {episodes: 300, horizon: 20}
test: {episodes: 2000, horizon: 40}

# The learner (wcs train): the per-plant shared network; with channel.channels < m it trains the
# scheduling head (a Plackett-Luce choice of 4 plants and the power split among them).
learner:
  episodes: 200
  horizon: 20
  iterations: 200
  pretrain_iterations: 500
  exploration_std: [0.5, 0.05]
  policy: {architecture: per-plant, hidden: [32, 32]}
