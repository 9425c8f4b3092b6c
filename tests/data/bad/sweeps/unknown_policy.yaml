# expect: policies[1]: expected one of equal, control-aware, myopic-optimal, got 'greedy'
# line: 4
base: ../compose/good_base.yaml
policies: [equal, greedy]
