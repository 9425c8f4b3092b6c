# Middle of a chain: bad_value_two_bases_down.yaml -> chain_middle.yaml -> base_with_bad_alpha.yaml
base: base_with_bad_alpha.yaml
sample_period: 0.05
