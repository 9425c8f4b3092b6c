# expect: seeds[2]: expected distinct seeds, got 1 again
# line: 4
base: ../compose/good_base.yaml
seeds: [1, 2, 1]
