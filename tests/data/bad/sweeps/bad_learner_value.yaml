# expect: learner.iterations: learner.iterations: expected an integer, got 'many'
# line: 6
base: ../compose/good_base.yaml
run: train
learner:
  iterations: many
