sample_period: 0.1
power_budget: 3
plants:
  - generate: {count: 2, name: "p,{i}", model: scalar, alpha: 1}
