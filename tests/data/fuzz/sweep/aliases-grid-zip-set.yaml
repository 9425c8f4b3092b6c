# A seed for sweep_file_fuzz: anchors and aliases, a grid, a zip, set: and learner: maps.
base: ../../compose/good_base.yaml
run: train
preset: tuned
seeds: 2
policies: [equal, control-aware]
grid:
  power_budget: &budgets [1, 2.5, 4]
  plants[0].alpha: [0.5, 1.5]
zip:
  plants[1].alpha: [0.7, 0.9]
  observation.state_variance: [0.1, 0.2]
set:
  plants[0].controller: {Q: 1.0, R: &r 0.1}
  plants[1].controller.R: *r
learner:
  iterations: 3
  policy: {hidden: [8, 8]}
