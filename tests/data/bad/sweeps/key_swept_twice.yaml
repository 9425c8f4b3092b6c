# expect: zip.power_budget: expected each key to be swept once, got 'power_budget' again
# line: 7
base: ../compose/good_base.yaml
grid:
  power_budget: [1, 2]
zip:
  power_budget: [3, 4]
