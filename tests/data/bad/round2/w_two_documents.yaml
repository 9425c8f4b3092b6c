base: ../compose/good_base.yaml
run: baselines
---
run: train
