# The paper's experiment 2 with large-scale gains: each plant sits at its own distance from the
# access point (path loss max(d, 1)^-alpha) and sees log-normal shadowing of 4 dB, drawn once per
# episode, on top of Exp(1) fading: h = a_i s_i f. docs/channel-models.md.
name: shadowing
base: paper-noisy.yaml
power_budget: 6.0
channel:
  fading:
    model: iid-exponential
    shadowing_db: 4          # sigma of 10 log10 s, s ~ log-normal per (plant, episode)
    distance: [1, 1, 1.2, 1.2, 1.4, 1.4, 1.6, 1.6, 1.8, 1.8]   # d_i, in reference distances
    path_loss_exponent: 2    # alpha
