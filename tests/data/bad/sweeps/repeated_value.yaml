# expect: grid.power_budget[2]: expected distinct values, got 1 again
# line: 5
base: ../compose/good_base.yaml
grid:
  power_budget: [1, 2, 1]
