# The four inverted pendulums of pendulum-nonlinear.yaml written as expressions (model: expression)
# instead of the built-in pendulum model: the same equations, parameters, weights and seed, so the
# two files give the same results (to the integrator's rounding, about 1e-13 in the states) on
# common random numbers. A template for writing your own plant; see docs/expression-plants.md.
# Units: SI.
name: pendulum-expression
sample_period: 0.05         # Ts, s
dynamics: nonlinear         # CVODE between sample instants, input held (zero-order hold)
power_budget: 4.0
seed: 1

plant_defaults:
  controller: {Q: [1.0, 0.1], R: 0.1}   # LQR weights: Qc = diag(1, 0.1) on (theta, omega)
  process_noise: [1.0e-4, 1.0e-3]       # W = diag, rad^2 and (rad/s)^2
  initial_state: [0.01, 0.01]           # S0 = diag: 0.1 rad and 0.1 rad/s standard deviations
  cost: [1.0, 0.1]                      # Q of the stage cost
  fading_rate: 1.0

plants:
  - generate:
      count: 4
      name: "pend{i}"
      model: expression
      states: [theta, omega]            # angle from upright (rad), angular velocity (rad/s)
      inputs: [torque]                  # N m
      params:
        g: 9.81                         # m/s^2
        l: {linspace: [0.8, 1.6]}       # m, one length per generated plant
        m: 1.0                          # kg, point mass at the tip
        b: 0.1                          # N m s/rad, viscous damping
      f:                                # dx/dt, one expression per state
        - omega
        - g/l*sin(theta) - b/(m*l^2)*omega + torque/(m*l^2)
      jacobian:                         # optional; without it, central differences are used
        dfdx: [[0, 1], ["g/l*cos(theta)", "-b/(m*l^2)"]]
        dfdu: [[0], ["1/(m*l^2)"]]
      operating_point: {x: [0, 0], u: [0]}   # upright at rest (the default, written out)

observation:
  state_variance: 0.0
  fading_variance: 0.0

integrator: {method: bdf, rtol: 1.0e-8, atol: 1.0e-10}
train: {episodes: 300, horizon: 20}
test: {episodes: 500, horizon: 60}
