base: ../compose/good_base.yaml
run: baselines
learner:
  iterashuns: 5
