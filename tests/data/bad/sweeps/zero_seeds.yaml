# expect: seeds: expected an integer >= 1, got '0'
# line: 4
base: ../compose/good_base.yaml
seeds: 0
