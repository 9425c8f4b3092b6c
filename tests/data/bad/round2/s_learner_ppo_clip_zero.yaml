sample_period: 0.1
power_budget: 3
plants:
  - {name: a, model: scalar, alpha: 1.2}
  - {name: b, model: scalar, alpha: 0.8}
learner:
  iterations: 3
  algorithm: ppo
  ppo_clip: 0
