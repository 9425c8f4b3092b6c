# expect: plants[0].params._pi: plant 'p': expected a name of your own, got '_pi', which is a muparser built-in
# line: 12
sample_period: 0.05
power_budget: 1
dynamics: nonlinear
plants:
  - name: p
    model: expression
    states: [x]
    inputs: [u]
    params:
      _pi: 3.14
    f: ["x + u"]
