base: ../compose/good_base.yaml
run: baselines
learner:
  iterations: many
