# expect: set.test.episodes: test.episodes: expected an integer >= 1, got 0
# line: 6
base: ../compose/good_base.yaml
set:
  test:
    episodes: 0
