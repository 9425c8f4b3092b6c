# expect: base: missing required key 'base'
grid:
  power_budget: [1, 2]
