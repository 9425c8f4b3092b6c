# expect: expected a map of scenario keys (sample_period, power_budget, plants, ...), got a list of 1 entries
# where: list_base.yaml:2
base: list_base.yaml
