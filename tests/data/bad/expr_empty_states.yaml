# expect: plants[0].states: plant 'p': expected at least one state name, got an empty list
# line: 9
sample_period: 0.05
power_budget: 1
dynamics: nonlinear
plants:
  - name: p
    model: expression
    states: []
    inputs: [u]
    f: ["u"]
