# expect: plants[0].model: expected one of scalar, linear, pendulum, cartpole, expression, got 'pendulm'
# line: 8
sample_period: 0.1
power_budget: 1
dynamics: nonlinear
plants:
  - name: a
    model: pendulm
