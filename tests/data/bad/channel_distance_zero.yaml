# expect: channel.fading.distance: expected a distance in (0, 1e6] (reference distance 1), got 0
# line: 10
sample_period: 0.1
power_budget: 1
plants:
  - {name: a, model: scalar, alpha: 1}
  - {name: b, model: scalar, alpha: 2}
channel:
  fading:
    distance: [1, 0]
