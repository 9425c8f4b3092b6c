# The paper's experiment 2 with an SINR-threshold receiver: a packet arrives when
# h p / sigma2 >= gamma (no interference: the plants are on orthogonal resources), which over
# Exp(lambda) fading happens with probability exp(-lambda gamma sigma2 / p).
# docs/channel-models.md.
name: sinr
base: paper-noisy.yaml
channel:
  success:
    model: sinr-threshold   # exponential (the paper) | sinr-threshold | expression
    threshold: 1.0          # gamma
    noise: 0.1              # sigma2
