# myopic-optimal water-fills for the exponential law only: an SINR threshold is refused (exit 2).
base: ../../../../scenarios/paper-noisy.yaml
channel:
  success: {model: sinr-threshold, threshold: 1, noise: 0.1}
