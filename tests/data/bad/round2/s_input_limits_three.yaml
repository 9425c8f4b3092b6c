sample_period: 0.1
power_budget: 3
plant_defaults:
  input_limits: [-1.0, 0.0, 1.0]
plants:
  - {name: a, model: scalar, alpha: 1.2}
