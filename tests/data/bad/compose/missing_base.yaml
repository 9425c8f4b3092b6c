# expect: base: cannot open 'not_there.yaml'
# where: missing_base.yaml:3
base: not_there.yaml
power_budget: 2
