# expect: channel.channels: expected an integer in [1, 2] (at most the number of plants), got 3
# line: 11
sample_period: 0.1
power_budget: 1
plants:
  - name: a
    model: scalar
    alpha: 1
  - {name: b, model: scalar, alpha: 1}
channel:
  channels: 3
