# expect: channel.success.threshold: expected an SINR threshold gamma > 0, got 0
# line: 11
sample_period: 0.1
power_budget: 1
plants:
  - {name: a, model: scalar, alpha: 1}
  - {name: b, model: scalar, alpha: 2}
channel:
  success:
    model: sinr-threshold
    threshold: 0
    noise: 1
