# expect: channel.fading.correlation: expected a correlation rho in [0, 1), got 1
# line: 11
sample_period: 0.1
power_budget: 1
plants:
  - {name: a, model: scalar, alpha: 1}
  - {name: b, model: scalar, alpha: 2}
channel:
  fading:
    model: gauss-markov
    correlation: 1
