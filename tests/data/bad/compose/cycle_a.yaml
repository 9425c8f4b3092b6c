# expect: base: expected base files that do not include each other, got the cycle
# where: cycle_b.yaml:3
base: cycle_b.yaml
power_budget: 2
