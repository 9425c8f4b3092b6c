# expect: plants[0].f[1]: expected a string, got a list of 2 entries
# line: 11
sample_period: 0.05
power_budget: 1
dynamics: nonlinear
plants:
  - name: p
    model: expression
    states: [theta, omega]
    inputs: [torque]
    f: [omega, [theta, torque]]
