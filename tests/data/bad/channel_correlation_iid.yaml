# expect: channel.fading.correlation: expected no correlation with model iid-exponential
# line: 10
sample_period: 0.1
power_budget: 1
plants:
  - {name: a, model: scalar, alpha: 1}
  - {name: b, model: scalar, alpha: 2}
channel:
  fading:
    correlation: 0.5
