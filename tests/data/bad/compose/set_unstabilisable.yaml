# expect: plant 'b'
# where: --set plants[1].beta=0
# set: plants[1].beta=0
base: good_base.yaml
