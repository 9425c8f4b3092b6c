# expect: plants[0].f[0]: plant 'p': in "2*x +* u" at character 6: unexpected operator "*"
# line: 12
sample_period: 0.05
power_budget: 1
dynamics: nonlinear
plants:
  - name: p
    model: expression
    states: [x]
    inputs: [u]
    f:
      - 2*x +* u
