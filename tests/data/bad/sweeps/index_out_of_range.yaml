# expect: zip.plants[5].alpha[0]: plants: expected an index below 2 (the list has 2 entries), got 5
# line: 5
base: ../compose/good_base.yaml
zip:
  plants[5].alpha: [1, 2]
