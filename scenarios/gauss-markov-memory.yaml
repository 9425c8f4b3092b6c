# scenarios/gauss-markov.yaml (the paper's experiment 2 over Gauss-Markov fading, rho = 0.9) with
# noisier fading observations and a fading memory: the access point keeps the observations of
# the two previous sample instants besides the current one, and a learned policy takes all three
# as inputs. With rho = 0.9 consecutive fading powers have correlation rho^2 = 0.81, so the
# earlier observations sharpen the estimate of today's (and tomorrow's) fading; with i.i.d.
# fading they carry nothing. docs/channel-models.md, "Fading memory".
base: gauss-markov.yaml
name: gauss-markov-memory
observation:
  fading_variance: 1.0      # h_obs = h + v_h, v_h ~ N(0, 1): as large as the fading's own variance
  fading_memory: 2          # h_obs of steps t-1 and t-2 as well (K = 2)
