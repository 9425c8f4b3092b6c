# expect: channel.interference: expected a success law that sees interference
# line: 9
sample_period: 0.1
power_budget: 1
plants:
  - {name: a, model: scalar, alpha: 1}
  - {name: b, model: scalar, alpha: 2}
channel:
  interference:
    gains: [[0, 0.1], [0.1, 0]]
