# Base of unstabilisable_in_base.yaml: plant stuck has no input (beta 0) and is unstable.
sample_period: 0.1
power_budget: 3
plants:
  - name: fine
    model: scalar
    alpha: 1
  - name: stuck
    model: scalar
    alpha: 1
    beta: 0
