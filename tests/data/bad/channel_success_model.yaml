# expect: channel.success.model: expected one of exponential, sinr-threshold, expression, got 'rayleigh'
# line: 10
sample_period: 0.1
power_budget: 1
plants:
  - {name: a, model: scalar, alpha: 1}
  - {name: b, model: scalar, alpha: 2}
channel:
  success:
    model: rayleigh
