# expect: observation.noise: unknown key 'noise', expected one of state_variance
# where: --set observation.noise=0.1
# set: observation.noise=0.1
base: good_base.yaml
