# expect: power_budgett: unknown key 'power_budgett'
# where: unknown_key_in_child.yaml:4
base: good_base.yaml
power_budgett: 2
