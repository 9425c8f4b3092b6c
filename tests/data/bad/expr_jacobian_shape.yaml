# expect: plants[0].jacobian.dfdx: plant 'p': expected 2 rows (one per state: theta, omega), got 1
# line: 13
sample_period: 0.05
power_budget: 1
dynamics: nonlinear
plants:
  - name: p
    model: expression
    states: [theta, omega]
    inputs: [torque]
    f: [omega, "9.81*sin(theta) + torque"]
    jacobian:
      dfdx: [[0, 1]]
      dfdu: [[0], [1]]
