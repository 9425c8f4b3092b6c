# A one-step packet delay (docs/model.md, "Packet delay"): the input each controller computes
# from x_k travels during the sample period and is applied from k + 1 on, if its packet arrived;
# until then the plant applies what the loss action says (here hold). Otherwise the paper's
# experiment 1 (paper-clean.yaml) with 10 plants instead of 15, so that the budget of 6 goes
# further. Compare with channel.delay: 0 on common random numbers (control-aware, 500 episodes:
# mean cost 7241 delayed, 2010 without the delay):
#   wcs simulate scenarios/packet-delay.yaml --episodes 500 --set channel.delay=0
name: packet-delay
sample_period: 0.1
dynamics: linear
power_budget: 6.0
seed: 1

plant_defaults:
  controller: {Q: 1.0, R: 0.1}
  process_noise: 1.0
  initial_state: 1.0
  cost: 1.0
  fading_rate: 1.0

plants:
  - generate:
      count: 10
      name: "p{i}"
      model: scalar
      alpha: {linspace: [0.5, 2.0]}
      beta: 1.0

observation:
  state_variance: 0.0
  fading_variance: 0.0

channel:
  delay: 1                  # sample periods: 0 (the paper) or 1

loss_action: hold           # a lost (or not yet arrived) packet holds the last input
discount: 0.95
train: {episodes: 1000, horizon: 5}
test: {episodes: 2000, horizon: 30}
