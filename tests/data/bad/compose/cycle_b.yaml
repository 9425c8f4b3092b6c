# The other half of the cycle of cycle_a.yaml.
sample_period: 0.1
base: cycle_a.yaml
