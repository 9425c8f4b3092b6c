sample_period: 0.1
power_budget: 3
plants:
  - {name: a, model: scalar, alpha: 1.2}
  - {name: b, model: scalar, alpha: 0.8}
learner:
  episodes: 301
  baseline: paired
