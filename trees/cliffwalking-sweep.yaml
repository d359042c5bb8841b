# b3py sweep trees/cliffwalking-sweep.yaml --jobs 2
# Tune the shipped CliffWalking tree's learning action: its step size, exploration and discount.
# 12 points of Optuna's TPE sampler, each scored by 4 trials of 100 episodes on training seed 0
# (the greedy tree's exact return after 100 episodes: few enough that a slow learner scores
# below the optimum -13); the best point and the tree's own settings then run on held-out seeds
# 1-3. The benchmark table (docs/benchmarks.md) uses seed 1000, apart from both.
scenario: gym:CliffWalking-v1
tree: cliffwalking.json
episodes: 100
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
  Move:
    alpha: {low: 0.1, high: 1.0}
    epsilon: {low: 0.02, high: 0.3}
    gamma: [0.9, 0.99, 1.0]
