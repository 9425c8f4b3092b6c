# expect: plants[0].f[1]: plant 'my_pendulum': in "g/l*sin(theta + torque" at the end: missing parenthesis
# line: 14
sample_period: 0.05
power_budget: 1
dynamics: nonlinear
plants:
  - name: my_pendulum
    model: expression
    states: [theta, omega]
    inputs: [torque]
    params: {g: 9.81, l: 1.0}
    f:
      - omega
      - g/l*sin(theta + torque
