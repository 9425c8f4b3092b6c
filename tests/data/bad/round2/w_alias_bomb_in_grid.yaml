base: ../compose/good_base.yaml
run: baselines
# anchors first, then a grid value that expands to 10^7 nodes
set:
  power_budget: 3
grid:
  plants[0].controller: [&v0 [1, 1, 1, 1, 1, 1, 1, 1, 1, 1], &v1 [*v0, *v0, *v0, *v0, *v0, *v0, *v0, *v0, *v0, *v0], &v2 [*v1, *v1, *v1, *v1, *v1, *v1, *v1, *v1, *v1, *v1], &v3 [*v2, *v2, *v2, *v2, *v2, *v2, *v2, *v2, *v2, *v2], &v4 [*v3, *v3, *v3, *v3, *v3, *v3, *v3, *v3, *v3, *v3], &v5 [*v4, *v4, *v4, *v4, *v4, *v4, *v4, *v4, *v4, *v4], [*v5, *v5, *v5, *v5, *v5, *v5, *v5, *v5, *v5, *v5]]
