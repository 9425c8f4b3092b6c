# expect: channel.interference.layout: expected either gains or layout, got both
# line: 12
sample_period: 0.1
power_budget: 1
plants:
  - {name: a, model: scalar, alpha: 1}
  - {name: b, model: scalar, alpha: 2}
channel:
  success: {model: sinr-threshold, threshold: 1, noise: 1}
  interference:
    gains: [[0, 0.1], [0.1, 0]]
    layout: {area: 3}
