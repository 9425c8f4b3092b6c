# expect: expected one YAML document
# line: 9
sample_period: 0.1
power_budget: 1
plants:
  - name: a
    model: scalar
    alpha: 1
---
name: second
