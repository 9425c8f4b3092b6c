# Twenty-four plants of three kinds on one channel, to show that every figure tells 24 plants
# apart (docs/statistics.md, one colour per plant from a 24-colour palette): twelve of the
# paper's scalar plants, six inverted pendulums of different lengths and six water tanks written
# as expressions (level held at 1 m); mix-12 twice over. Dynamics
# linearised: each plant steps the exact discretisation of its linearisation, so a test set of
# a few thousand episodes takes seconds. Units: SI.
name: mix-24
sample_period: 0.05         # Ts, s
dynamics: linearised
power_budget: 16.0          # p_max for 24 plants: 2/3 each under the equal split
seed: 11

plant_defaults:
  controller: {R: 0.1}      # LQR: Qc = I, Rc = 0.1 (Q and R of a plant's own win)
  fading_rate: 1.0          # h ~ Exp(1)

plants:
  - generate:               # dx/dt = alpha x + u, 1/s
      count: 12
      name: "scalar{i}"
      model: scalar
      alpha: {linspace: [0.5, 2.0]}
      process_noise: 0.01
      initial_state: 0.1
  - generate:               # angle from upright, torque input
      count: 6
      name: "pend{i}"
      model: pendulum
      length: {linspace: [0.8, 1.6]}   # m
      mass: 1.0             # kg
      damping: 0.1          # N m s/rad
      controller: {Q: [1.0, 0.1]}
      process_noise: [1.0e-4, 1.0e-3]
      initial_state: [0.01, 0.01]
      cost: [1.0, 0.1]
  - generate:               # Torricelli outflow: A dh/dt = q - a sqrt(2 g h)
      count: 6
      name: "tank{i}"
      model: expression
      states: [level]       # water level, m
      inputs: [inflow]      # m^3/s
      params: {area: 0.5, a: 0.01, g: 9.81}
      f: ["(inflow - a*sqrt(2*g*max(level, 0)))/area"]
      operating_point:      # hold the level at 1 m: q* = a sqrt(2 g h*)
        x: [1.0]
        u: [0.04429446918070021]
      controller: {Q: 1.0, R: 100.0}
      process_noise: 1.0e-4 # m^2
      initial_state: 0.01   # m^2
      cost: 1.0

observation:
  state_variance: 0.01      # x_obs = x + v_x
  fading_variance: 0.05     # h_obs = h + v_h

train: {episodes: 300, horizon: 20}
test: {episodes: 5000, horizon: 60}
