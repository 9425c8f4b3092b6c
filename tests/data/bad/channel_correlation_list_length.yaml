# expect: channel.fading.correlation: expected a number or a list of 2 numbers (one per plant), got a list of 3
# line: 11
sample_period: 0.1
power_budget: 1
plants:
  - {name: a, model: scalar, alpha: 1}
  - {name: b, model: scalar, alpha: 2}
channel:
  fading:
    model: gauss-markov
    correlation: [0.1, 0.2, 0.3]
