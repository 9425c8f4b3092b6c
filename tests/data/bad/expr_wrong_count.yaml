# expect: plants[0].f: plant 'my_pendulum': expected 2 expressions (one per state: theta, omega), got 1
# line: 12
sample_period: 0.05
power_budget: 1
dynamics: nonlinear
plants:
  - name: my_pendulum
    model: expression
    states: [theta, omega]
    inputs: [torque]
    params: {g: 9.81, l: 1.0}
    f: ["omega"]
