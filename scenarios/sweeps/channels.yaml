# The number of orthogonal channels of scheduling-20x4 (20 plants) from 1 to 20, the scheduling
# baselines only (docs/scheduling.md): well under a minute on one core.
#   wcs sweep scenarios/sweeps/channels.yaml --out /tmp/channels
name: channels
base: ../scheduling-20x4.yaml
run: baselines
policies: [round-robin, largest-x-first, max-weight]
grid:
  channel.channels: [1, 2, 4, 8, 12, 20]
set:
  test.episodes: 1000
