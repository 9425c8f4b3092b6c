# expect: channel.fading.path_loss_exponent: expected an exponent in [0, 10], got 12
# line: 10
sample_period: 0.1
power_budget: 1
plants:
  - {name: a, model: scalar, alpha: 1}
  - {name: b, model: scalar, alpha: 2}
channel:
  fading:
    path_loss_exponent: 12
