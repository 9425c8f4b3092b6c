base: ../compose/good_base.yaml
run: baselines
set:
  plants[0].extra:
    v0: &v0 [1, 1, 1, 1, 1, 1, 1, 1, 1, 1]
    v1: &v1 [*v0, *v0, *v0, *v0, *v0, *v0, *v0, *v0, *v0, *v0]
    v2: &v2 [*v1, *v1, *v1, *v1, *v1, *v1, *v1, *v1, *v1, *v1]
    v3: &v3 [*v2, *v2, *v2, *v2, *v2, *v2, *v2, *v2, *v2, *v2]
    v4: &v4 [*v3, *v3, *v3, *v3, *v3, *v3, *v3, *v3, *v3, *v3]
    v5: &v5 [*v4, *v4, *v4, *v4, *v4, *v4, *v4, *v4, *v4, *v4]
    v6: &v6 [*v5, *v5, *v5, *v5, *v5, *v5, *v5, *v5, *v5, *v5]
