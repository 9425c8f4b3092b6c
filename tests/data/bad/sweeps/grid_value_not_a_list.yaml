# expect: grid.power_budget: expected a non-empty list of values, got '3'
# line: 5
base: ../compose/good_base.yaml
grid:
  power_budget: 3
