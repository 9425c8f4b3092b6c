# Four unstable scalar plants on one shared channel that interfere: interference_i =
# sum_{j != i} G_ij p_j with G from positions (transmitters uniform in a 6 x 6 square, each
# receiver at its distance d_i, path loss max(d, 1)^-alpha), and an SINR-threshold receiver:
# the packet of plant i arrives when h_i p_i / (sigma2 + interference_i) >= gamma.
# docs/channel-models.md.
name: interference
sample_period: 0.1
dynamics: linear
power_budget: 4.0
seed: 1
plant_defaults:
  controller: {Q: 1.0, R: 0.1}
  process_noise: 1.0
  initial_state: 1.0
  cost: 1.0
plants:
  - generate:
      count: 4
      name: "p{i}"
      model: scalar
      alpha: {linspace: [0.5, 1.5]}
      beta: 1.0
channel:
  fading:
    rate: 1.0               # lambda of every plant (or a list, one per plant)
    distance: 1.0
    path_loss_exponent: 3
  success:
    model: sinr-threshold
    threshold: 0.5          # gamma
    noise: 0.05             # sigma2
  interference:
    layout: {area: 6, seed: 3}   # or gains: [[0, G12, ...], ...], an m x m matrix
test: {episodes: 2000, horizon: 40}
