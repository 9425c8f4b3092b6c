# expect: plants[1].alhpa: unknown key 'alhpa'
# where: --set plants.1.alhpa=2
# set: plants.1.alhpa=2
base: good_base.yaml
