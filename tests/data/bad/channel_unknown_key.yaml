# expect: channel.fadeing: unknown key 'fadeing', expected one of fading, success, interference
# line: 9
sample_period: 0.1
power_budget: 1
plants:
  - {name: a, model: scalar, alpha: 1}
  - {name: b, model: scalar, alpha: 2}
channel:
  fadeing: {model: gauss-markov}
