# expect: plants: expected an index below 2 (the list has 2 entries), got 7
# where: --set plants[7].alpha=1
# set: plants[7].alpha=1
base: good_base.yaml
