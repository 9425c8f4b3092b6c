base: ../compose/good_base.yaml
run: baselines
grid:
  power_budget: [0.5, 2, 5e-1]
