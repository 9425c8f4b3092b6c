# expect: plants[0].operating_point: plant 'p': expected an equilibrium f(x*, u*) = 0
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
    operating_point: {x: [1], u: [0]}
