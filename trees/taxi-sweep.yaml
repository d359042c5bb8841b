# b3py sweep trees/taxi-sweep.yaml --jobs 2
# Tune the shipped Taxi MAXQ tree's learning nodes: the top-level choice (the learning composite
# "Where next?": which landmark to drive to) and the exploration of each of the four Navigate
# actions ("Drive to R"...: a learning action over the four moves). 24 points of Optuna's TPE
# sampler, each scored by 4 trials of 400 episodes on training seed 0 (the greedy tree's exact
# return from all 300 start states after 400 episodes: a budget at which the slower settings
# are not optimal yet); the best point and the tree's own settings then run on held-out seeds
# 1-3. The benchmark table (docs/benchmarks.md) uses seed 1000, apart from both. The Navigate
# actions keep α 1 (their moves are deterministic; in a first sweep the points that set it below
# 1 scored 1.2-3.0 after 400 episodes, far from the optimum 7.93).
scenario: gym:Taxi-v4
tree: taxi-maxq.json
episodes: 400
trials_per_point: 4
seed: 0
sampler: tpe
startup_points: 10
batch: 2
objective: return
budget:
  points: 24
train_seeds: [0]
holdout_seeds: {from: 1, to: 3}
holdout_trials: 4
space:
  Where next?:
    alpha: {low: 0.02, high: 0.5, log: true}
    gamma: [0.9, 0.99, 1.0]
    epsilon: {low: 0.02, high: 0.3}
  Drive to R:
    epsilon: {low: 0.02, high: 0.3}
  Drive to G:
    epsilon: {low: 0.02, high: 0.3}
  Drive to Y:
    epsilon: {low: 0.02, high: 0.3}
  Drive to B:
    epsilon: {low: 0.02, high: 0.3}
