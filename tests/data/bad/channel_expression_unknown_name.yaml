# expect: channel.success.expression: in 'h*p*q' at character 5: unknown name 'q'
# line: 11
sample_period: 0.1
power_budget: 1
plants:
  - {name: a, model: scalar, alpha: 1}
  - {name: b, model: scalar, alpha: 2}
channel:
  success:
    model: expression
    expression: "h*p*q"
