# expect: policies[1]: expected one of equal, control-aware, myopic-optimal, round-robin, largest-x-first, max-weight, got 'greedy'
# line: 4
base: ../compose/good_base.yaml
policies: [equal, greedy]
