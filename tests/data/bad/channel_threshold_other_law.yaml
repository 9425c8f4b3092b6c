# expect: channel.success.threshold: expected no threshold with model exponential, got one
# line: 11
sample_period: 0.1
power_budget: 1
plants:
  - {name: a, model: scalar, alpha: 1}
  - {name: b, model: scalar, alpha: 2}
channel:
  success:
    model: exponential
    threshold: 1
