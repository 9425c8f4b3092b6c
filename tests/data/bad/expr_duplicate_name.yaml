# expect: plants[0].params.theta: plant 'p': expected distinct names, got 'theta' again (already a state)
# line: 12
sample_period: 0.05
power_budget: 1
dynamics: nonlinear
plants:
  - name: p
    model: expression
    states: [theta, omega]
    inputs: [torque]
    params:
      theta: 1.0
    f: [omega, "sin(theta) + torque"]
