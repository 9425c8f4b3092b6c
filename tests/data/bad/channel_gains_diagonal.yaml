# expect: channel.interference.gains: expected a zero diagonal (a plant does not interfere with itself), got 0.5 in row 1, column 1
# line: 11
sample_period: 0.1
power_budget: 1
plants:
  - {name: a, model: scalar, alpha: 1}
  - {name: b, model: scalar, alpha: 2}
channel:
  success: {model: sinr-threshold, threshold: 1, noise: 1}
  interference:
    gains: [[0.5, 0.1], [0.1, 0]]
