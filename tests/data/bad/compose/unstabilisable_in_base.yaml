# expect: plants[1]: plant 'stuck'
# where: unstabilisable_base.yaml:8
base: unstabilisable_base.yaml
