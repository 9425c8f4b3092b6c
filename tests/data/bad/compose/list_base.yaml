# A scenario that is a list, not a map (base of base_is_a_list.yaml).
- sample_period: 0.1
