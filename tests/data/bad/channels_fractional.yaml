# expect: channel.channels: expected an integer
# line: 8
sample_period: 0.1
power_budget: 1
plants:
  - {name: a, model: scalar, alpha: 1}
channel:
  channels: 1.5
