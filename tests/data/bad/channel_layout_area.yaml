# expect: channel.interference.layout.area: expected a side in (0, 1e6], got -1
# line: 11
sample_period: 0.1
power_budget: 1
plants:
  - {name: a, model: scalar, alpha: 1}
  - {name: b, model: scalar, alpha: 2}
channel:
  success: {model: sinr-threshold, threshold: 1, noise: 1}
  interference:
    layout: {area: -1}
