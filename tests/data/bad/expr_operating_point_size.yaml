# expect: plants[0].operating_point.u: plant 'p': expected 1 values (one per input), got 2
# line: 12
sample_period: 0.05
power_budget: 1
dynamics: nonlinear
plants:
  - name: p
    model: expression
    states: [x]
    inputs: [u]
    f: ["-x + u"]
    operating_point: {x: [0], u: [0, 0]}
