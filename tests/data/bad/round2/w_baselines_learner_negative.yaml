base: ../compose/good_base.yaml
run: baselines
learner:
  grad_clip: -3
