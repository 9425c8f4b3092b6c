# expect: grid.plants[x].alpha: expected a scenario key path such as power_budget
# line: 5
base: ../compose/good_base.yaml
grid:
  plants[x].alpha: [1, 2]
