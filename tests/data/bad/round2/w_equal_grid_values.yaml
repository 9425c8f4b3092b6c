base: ../compose/good_base.yaml
run: baselines
grid:
  power_budget: [1, 1.0, 1e0]
