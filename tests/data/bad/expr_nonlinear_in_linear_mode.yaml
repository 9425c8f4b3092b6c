# expect: plants[0].model: expected a linear model because dynamics is linear, got expressions f that are not affine
# line: 8
sample_period: 0.05
power_budget: 1
dynamics: linear
plants:
  - name: p
    model: expression
    states: [theta, omega]
    inputs: [torque]
    f: [omega, "9.81*sin(theta) + torque"]
