# expect: power_budget: expected a map to look up 'max' in, got '3'
# where: --set power_budget.max=1
# set: power_budget.max=1
base: good_base.yaml
