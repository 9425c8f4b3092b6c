# expect: plants[0].f[0]: plant 'p': in "x = u" at character 3: expected an expression, got an assignment '=' (use == to compare)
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
      - x = u
