base: ../compose/good_base.yaml
run: baselines
grid:
  plants[0].alpha: [+1.5, 1.50]
