# expect: plants[0].f[0]: plant 'p': expression "1/x + u" is inf at the operating point (x = 0, u = 0), expected a finite value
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
      - 1/x + u
