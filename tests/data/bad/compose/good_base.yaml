# A valid scenario that the cases below extend (not a case itself: no expect line).
sample_period: 0.1
power_budget: 3
plants:
  - name: a
    model: scalar
    alpha: 1.2
  - name: b
    model: scalar
    alpha: 0.8
