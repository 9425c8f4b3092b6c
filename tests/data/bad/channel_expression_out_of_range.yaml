# expect: channel.success.expression: expected a probability in [0, 1]
# line: 11
sample_period: 0.1
power_budget: 1
plants:
  - {name: a, model: scalar, alpha: 1}
  - {name: b, model: scalar, alpha: 2}
channel:
  success:
    model: expression
    expression: "2*h*p"
