# Actuator saturation (docs/model.md, "Input saturation"): four inverted pendulums as in
# pendulum-nonlinear.yaml, started further from upright, whose motors deliver at most 10 N m. The
# LQR gain is unchanged; every applied torque is clipped to [-10, 10] in every dynamics mode, and
# wcs simulate reports the share of clipped inputs (control-aware, 100 episodes: 7.7% clipped,
# mean cost 119 against 11.6 without limits: a pendulum that starts too far out falls). Compare:
#   wcs simulate scenarios/input-saturation.yaml --episodes 100 --set plant_defaults.input_limits=[-1000,1000]
# Units: SI.
name: input-saturation
sample_period: 0.05         # Ts, s
dynamics: nonlinear         # CVODE between sample instants; linear and linearised clip the same way
power_budget: 4.0
seed: 1

plant_defaults:
  controller: {Q: [1.0, 0.1], R: 0.1}   # LQR weights on (theta, omega)
  process_noise: [1.0e-4, 1.0e-3]
  initial_state: [0.04, 0.04]           # 0.2 rad and 0.2 rad/s standard deviations
  cost: [1.0, 0.1]
  fading_rate: 1.0
  input_limits: [-10.0, 10.0]           # [lo, hi] of the torque, N m (u* = 0 inside)

plants:
  - generate:
      count: 4
      name: "pend{i}"
      model: pendulum
      g: 9.81
      length: {linspace: [0.8, 1.6]}
      mass: 1.0
      damping: 0.1

observation:
  state_variance: 0.0
  fading_variance: 0.0

integrator: {method: bdf, rtol: 1.0e-8, atol: 1.0e-10}
train: {episodes: 300, horizon: 20}
test: {episodes: 500, horizon: 60}
