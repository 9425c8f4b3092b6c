sample_period: 0.1
power_budget: 3
plants:
  - {name: a, model: scalar, alpha: 1.2}
  - {name: b, model: scalar, alpha: 0.8}
  - name: esc
    model: expression
    states: [x]
    inputs: [u]
    f: ["sqrt(x) + u"]
    operating_point: {x: [0.0], u: [0.0]}
