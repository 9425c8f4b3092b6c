# expect: base: cannot open 'no-such-scenario.yaml'
# line: 3
base: no-such-scenario.yaml
