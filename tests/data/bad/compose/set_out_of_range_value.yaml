# expect: power_budget: expected a number > 0, got -1
# where: --set power_budget=-1
# set: power_budget=-1
base: good_base.yaml
