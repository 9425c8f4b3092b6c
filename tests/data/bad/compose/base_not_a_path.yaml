# expect: base: expected the path of a scenario file (relative to this file), got a list of 2 entries
# where: base_not_a_path.yaml:3
base: [good_base.yaml, other.yaml]
