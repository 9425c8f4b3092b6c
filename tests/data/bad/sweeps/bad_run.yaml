# expect: run: expected baselines or train, got 'everything'
# line: 4
base: ../compose/good_base.yaml
run: everything
