# Six different plants share one channel: three of the paper's scalar plants, an inverted
# pendulum, a cart-pole and a water tank written as expressions (model: expression) whose
# operating point is not zero. CVODE integrates every plant's own equations between sample
# instants; the AP observes states and fading with noise. Units: SI.
name: heterogeneous-mix
sample_period: 0.05         # Ts, s
dynamics: nonlinear         # CVODE between sample instants, input held (zero-order hold)
power_budget: 4.0           # p_max for six plants: 2/3 each under the equal split
seed: 7

plant_defaults:
  controller: {R: 0.1}      # LQR: Qc = I, Rc = 0.1 (Q and R of a plant's own win)
  fading_rate: 1.0          # h ~ Exp(1)

plants:
  - generate:               # dx/dt = alpha x + u, 1/s
      count: 3
      name: "scalar{i}"
      model: scalar
      alpha: {linspace: [0.5, 1.5]}
      process_noise: 0.01
      initial_state: 0.1
  - name: pendulum          # angle from upright, torque input
    model: pendulum
    length: 1.0             # m
    mass: 1.0               # kg
    damping: 0.1            # N m s/rad
    controller: {Q: [1.0, 0.1]}
    process_noise: [1.0e-4, 1.0e-3]
    initial_state: [0.01, 0.01]
    cost: [1.0, 0.1]
  - name: cartpole          # [position, velocity, pole angle, angular velocity], force input
    model: cartpole
    controller: {Q: [1.0, 0.1, 10.0, 1.0]}
    process_noise: [1.0e-5, 1.0e-4, 1.0e-5, 1.0e-4]
    initial_state: [1.0e-3, 1.0e-3, 1.0e-3, 1.0e-3]
    cost: [0.1, 0.01, 1.0, 0.1]
  - name: tank              # Torricelli outflow: A dh/dt = q - a sqrt(2 g h)
    model: expression
    states: [h]             # water level, m
    inputs: [q]             # inflow, m^3/s
    params: {area: 0.5, a: 0.01, g: 9.81}   # tank cross-section m^2, outlet area m^2, m/s^2
    f: ["(q - a*sqrt(2*g*max(h, 0)))/area"]   # no outflow from an empty tank
    operating_point:        # hold the level at 1 m: q* = a sqrt(2 g h*)
      x: [1.0]
      u: [0.04429446918070021]
    controller: {Q: 1.0, R: 100.0}   # inflow is expensive: R large against Q
    process_noise: 1.0e-4   # m^2
    initial_state: 0.01     # m^2: 0.1 m standard deviation around h* = 1 m
    cost: 1.0

observation:
  state_variance: 0.01      # x_obs = x + v_x, v_x ~ N(0, 0.01)
  fading_variance: 0.05     # h_obs = h + v_h

integrator: {method: bdf, rtol: 1.0e-8, atol: 1.0e-10}
train: {episodes: 300, horizon: 20}
test: {episodes: 2000, horizon: 60}
