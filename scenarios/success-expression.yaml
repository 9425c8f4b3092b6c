# A success law of your own: q(h, p, interference) as a muparser expression, checked to lie in
# [0, 1] when the file is read. Here the paper's law with the interference as extra noise,
# q = 1 - exp(-h p / (1 + interference)), and a given gain matrix G (interference_i =
# sum_{j != i} G_ij p_j). docs/channel-models.md.
name: success-expression
sample_period: 0.1
dynamics: linear
power_budget: 2.0
seed: 1
plants:
  - {name: a, model: scalar, alpha: 1.0}
  - {name: b, model: scalar, alpha: 1.5}
  - {name: c, model: scalar, alpha: 2.0}
channel:
  success:
    model: expression
    expression: "1 - exp(-h*p/(1 + interference))"
  interference:
    gains: [[0, 0.2, 0.1], [0.2, 0, 0.3], [0.1, 0.3, 0]]
test: {episodes: 2000, horizon: 40}
