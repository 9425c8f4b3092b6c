# expect: (an index is [k] with k a non-negative integer)
# where: --set plants[x].alpha=1
# set: plants[x].alpha=1
base: good_base.yaml
