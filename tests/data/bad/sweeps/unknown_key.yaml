# expect: gird: unknown key 'gird', expected one of base, name, run
# line: 4
base: ../compose/good_base.yaml
gird:
  power_budget: [1, 2]
