# expect: plants[0].jacobian.dfdx[1][0]: plant 'p': expected d f[1] / d theta, got "9.81" = 9.81 at the test point
# line: 15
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
      dfdx:
        - [0, 1]
        - ["9.81", 0]
      dfdu: [[0], [1]]
