# expect: channel.fading.rate: expected the fading rate in one place, got channel.fading.rate and the fading_rate of plant 'a'
# line: 8
sample_period: 0.1
power_budget: 1
plants:
  - {name: a, model: scalar, alpha: 1, fading_rate: 2}
channel:
  fading: {rate: 3}
