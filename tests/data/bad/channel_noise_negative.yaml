# expect: channel.success.noise: expected a noise power sigma2 >= 0, got -1
# line: 12
sample_period: 0.1
power_budget: 1
plants:
  - {name: a, model: scalar, alpha: 1}
  - {name: b, model: scalar, alpha: 2}
channel:
  success:
    model: sinr-threshold
    threshold: 1
    noise: -1
