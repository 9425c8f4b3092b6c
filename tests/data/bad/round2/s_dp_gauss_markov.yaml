# wcs dp handles Gauss-Markov fading for one plant only: with two plants it is refused (exit 2).
base: ../../../../scenarios/dp2.yaml
channel:
  fading: {model: gauss-markov, correlation: 0.5}
