# Base of bad_value_in_base.yaml: plant b's alpha is not a number.
sample_period: 0.1
power_budget: 3
plants:
  - name: a
    model: scalar
    alpha: 1.2
  - name: b
    model: scalar
    alpha: fast
