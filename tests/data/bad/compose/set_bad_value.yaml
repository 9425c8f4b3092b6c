# expect: plants[0].alpha: expected a number, got 'abc'
# where: --set plants[0].alpha=abc
# set: power_budget=4
# set: plants[0].alpha=abc
base: good_base.yaml
