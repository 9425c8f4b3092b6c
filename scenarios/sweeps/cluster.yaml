# A cluster-sized sweep: the power budget of the paper's experiment 2 at 8 values, 10 training
# seeds each (80 trainings, about 80 core-minutes). Meant for a Slurm job array
# (--shard i/N) or MPI (mpirun -n K wcs sweep ...); see docs/sweeps.md.
name: cluster
base: ../paper-noisy.yaml
run: train
grid:
  power_budget: [1, 1.5, 2, 3, 4, 6, 8, 12]
seeds: [1, 2, 3, 4, 5, 6, 7, 8, 9, 10]
set:
  test.episodes: 4000        # more test episodes than the paper's 2000: tighter error bars
learner:
  iterations: 2000
