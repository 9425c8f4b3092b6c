# expect: grid.observation.noise[0]: observation.noise: unknown key 'noise'
# line: 5
base: ../compose/good_base.yaml
grid:
  observation.noise: [0.1, 0.2]
