sample_period: 0.1
power_budget: 3
plants:
  - {name: a, model: scalar, alpha: 1.2,
     input_limits: [0.5, 2.0]}
