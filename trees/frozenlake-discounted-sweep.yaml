# b3py sweep trees/frozenlake-discounted-sweep.yaml --jobs 2
# trees/frozenlake-sweep.yaml again with a discount below 1: its best point (γ 1) left one
# benchmark trial in 20 at a greedy policy that loops safely for ever (with γ = 1 nothing makes
# a shorter way worth more than a safe loop). 16 points of Optuna's TPE sampler, each scored
# by 4 trials of 10,000 episodes on training seed 0 (the greedy tree's exact return); the best
# point and the tree's own settings then run on held-out seeds 1-3 (4 trials each). The
# benchmark table (docs/benchmarks.md) uses seed 1000, apart from both.
scenario: gym:FrozenLake-v1
tree: frozenlake.json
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
    epsilon: {low: 0.05, high: 0.6}
    gamma: [0.99, 0.995, 0.999]
