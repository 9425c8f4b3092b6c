# expect: observation.fading_delay: expected an integer in [0, 8], got 9
# line: 8
sample_period: 0.1
power_budget: 1
plants:
  - {name: a, model: scalar, alpha: 1}
observation:
  fading_delay: 9
