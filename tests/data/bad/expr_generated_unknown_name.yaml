# expect: plants[0].generate.f[0]: plant 'q1': in "-k*x + v" at character 8: unknown name 'v'
# line: 15
sample_period: 0.05
power_budget: 1
dynamics: nonlinear
plants:
  - generate:
      count: 3
      name: "q{i}"
      model: expression
      states: [x]
      inputs: [u]
      params: {k: {linspace: [1, 2]}}
      f:
        - -k*x + v
