base: ../compose/good_base.yaml
run: baselines
zip:
  power_budget: [2, 2.00]
  seed: [1, 2]
