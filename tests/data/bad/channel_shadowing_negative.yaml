# expect: channel.fading.shadowing_db: expected a standard deviation in dB in [0, 30], got -3
# line: 10
sample_period: 0.1
power_budget: 1
plants:
  - {name: a, model: scalar, alpha: 1}
  - {name: b, model: scalar, alpha: 2}
channel:
  fading:
    shadowing_db: -3
