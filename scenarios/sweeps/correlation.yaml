# The baselines over the time correlation of the fading: the paper's experiment 2 with
# Gauss-Markov fading (scenarios/gauss-markov.yaml) at rho from 0 (i.i.d., in distribution the
# paper's channel) to 0.99. Baselines only, short runs: well under a minute on two cores.
#   wcs sweep scenarios/sweeps/correlation.yaml --out runs/correlation --jobs 2
# docs/channel-models.md shows the figure.
name: correlation
base: ../gauss-markov.yaml
run: baselines
policies: [equal, control-aware, myopic-optimal]
grid:
  channel.fading.correlation: [0, 0.5, 0.8, 0.9, 0.95, 0.99]
seeds: 2
set:
  test.episodes: 1000
