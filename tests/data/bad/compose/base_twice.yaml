# expect: base: expected each key once, got 'base' again (first at line 3)
# where: base_twice.yaml:5
base: good_base.yaml
power_budget: 2
base: good_base.yaml
