# wcs dp solves the paper's channel only: Gauss-Markov fading is refused (exit 2).
base: ../../../../scenarios/dp1.yaml
channel:
  fading: {model: gauss-markov, correlation: 0.5}
