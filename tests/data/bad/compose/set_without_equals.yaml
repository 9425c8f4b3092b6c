# expect: expected KEY.PATH=VALUE, e.g. power_budget=8 or plants[2].alpha=1.5, got no '='
# where: --set power_budget
# set: power_budget
base: good_base.yaml
