# How the learned policy's advantage over the control-aware heuristic changes with the power
# budget p_max and the observation noise, over the paper's experiment 2 (scenarios/paper-noisy.yaml).
# 4 budgets x 3 noise levels = 12 points, 3 seeds each: 36 trainings of about a minute each on two
# cores at full size. docs/sweeps.md shows a reduced run:
#   wcs sweep scenarios/sweeps/pmax-noise.yaml --out runs/pmax-noise --jobs 2
name: pmax-noise
base: ../paper-noisy.yaml    # relative to this file
run: train                   # train a policy at every point and seed, then evaluate it and the baselines
grid:
  power_budget: [1.5, 3, 6, 12]
zip:                         # one axis: the state and fading noise variances move together
  observation.state_variance: [0, 0.4, 1.6]
  observation.fading_variance: [0, 0.4, 1.6]
seeds: 3                     # the scenario's seed + 0, 1, 2 (training and test streams)
learner:                     # over the scenario's learner: section (the tuned defaults)
  iterations: 2000
