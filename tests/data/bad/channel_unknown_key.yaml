# expect: unknown key 'chanels'
# line: 8
sample_period: 0.1
power_budget: 1
plants:
  - {name: a, model: scalar, alpha: 1}
channel:
  chanels: 1
