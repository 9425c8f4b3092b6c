# The paper's experiment 2 (scenarios/paper-noisy.yaml) over time-correlated fading: each plant's
# complex gain is a first-order Gauss-Markov process, g_t = rho g_{t-1} + sqrt(1 - rho^2) e_t,
# h = |g|^2 / lambda, so h stays Exp(lambda) at every step and corr(h_t, h_{t+k}) = rho^(2k).
# docs/channel-models.md.
name: gauss-markov
base: paper-noisy.yaml
channel:
  fading:
    model: gauss-markov     # iid-exponential (the paper) | gauss-markov
    correlation: 0.9        # rho in [0, 1): a number, or a list with one per plant
