# expect: power_budget: invalid YAML value
# where: --set power_budget=[1
# set: power_budget=[1
base: good_base.yaml
