# b3py sweep trees/frozenlake8x8-sweep.yaml --jobs 2
# Tune the shipped FrozenLake 8x8 tree's learning action: its step size (constant, or
# 1/visits^power down to a floor), its exploration and its discount. 16 points of Optuna's TPE sampler, each
# scored by 4 trials of 10,000 episodes on training seed 0 (the greedy tree's exact return);
# the best point and the tree's own settings then run on held-out seeds 1-3 (4 trials each).
# The benchmark table (docs/benchmarks.md) uses seed 1000, apart from both.
scenario: gym:FrozenLake8x8-v1
tree: frozenlake8x8.json
episodes: 10000
trials_per_point: 4
seed: 0
sampler: tpe
startup_points: 6
batch: 2
objective: return
budget:
  points: 16
train_seeds: [0]
holdout_seeds: {from: 1, to: 3}
holdout_trials: 4
space:
  Move:
    alpha: {low: 0.01, high: 0.3, log: true}
    alphaSchedule: [constant, visits]
    alphaMin: {low: 0.002, high: 0.05, log: true}
    alphaPower: {low: 0.5, high: 1.0}
    epsilon: {low: 0.05, high: 0.6}
    gamma: [0.99, 0.999, 1.0]
