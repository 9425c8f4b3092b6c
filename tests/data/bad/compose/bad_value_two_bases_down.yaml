# expect: plants[1].alpha: expected a number, got 'fast'
# where: base_with_bad_alpha.yaml:10
base: chain_middle.yaml
