# expect: grid.power_budget[1]: power_budget: expected a number > 0, got -2 (point 1: power_budget=-2)
# line: 7
base: ../compose/good_base.yaml
grid:
  power_budget:
    - 1
    - -2
