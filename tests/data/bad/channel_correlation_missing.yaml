# expect: channel.fading.correlation: missing required key 'correlation'
# line: 9
sample_period: 0.1
power_budget: 1
plants:
  - {name: a, model: scalar, alpha: 1}
  - {name: b, model: scalar, alpha: 2}
channel:
  fading:
    model: gauss-markov
