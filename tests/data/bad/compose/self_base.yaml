# expect: got the cycle
# where: self_base.yaml:3
base: self_base.yaml
