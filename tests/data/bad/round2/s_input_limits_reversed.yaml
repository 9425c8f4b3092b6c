sample_period: 0.1
power_budget: 3
plants:
  - {name: a, model: scalar, alpha: 1.2}
  - {name: b, model: scalar, alpha: 0.8,
     input_limits: [2.0, -2.0]}
