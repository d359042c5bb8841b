# b3py sweep trees/taxi-sweep.yaml --jobs 2
# Tune the shipped Taxi MAXQ tree's top-level choice (the learning composite "Where next?": which
# landmark to drive to), the four Navigate actions kept as shipped. 12 points of Optuna's TPE
# sampler, each scored by 4 trials of 400 episodes on training seed 0 (the greedy tree's exact
# return from all 300 start states after 400 episodes: a budget at which the slower settings
# are not optimal yet); the best point and the tree's own settings then run on held-out seeds
# 1-3. The benchmark table (docs/benchmarks.md) uses seed 1000, apart from both.
scenario: gym:Taxi-v4
tree: taxi-maxq.json
episodes: 400
trials_per_point: 4
seed: 0
sampler: tpe
startup_points: 6
batch: 2
objective: return
budget:
  points: 12
train_seeds: [0]
holdout_seeds: {from: 1, to: 3}
holdout_trials: 4
space:
  Where next?:
    alpha: {low: 0.02, high: 0.5, log: true}
    gamma: [0.9, 0.99, 1.0]
    epsilon: {low: 0.02, high: 0.3}
