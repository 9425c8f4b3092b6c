# expect: zip.plants[1].alpha: expected 3 values (as many as zip.plants[0].alpha), got 2
# line: 6
base: ../compose/good_base.yaml
zip:
  plants[0].alpha: [1, 2, 3]
  plants[1].alpha: [1, 2]
