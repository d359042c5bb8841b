# b3py sweep trees/blackjack-sweep.yaml --jobs 2
# Tune the shipped Blackjack tree's learning action: its step size (constant, or 1/visits down
# to a floor) and its exploration. 12 points of Optuna's TPE sampler, each scored by 2 trials of
# 200,000 hands on training seed 0 (the frozen greedy policy's exact expected return over every
# deal; the benchmark table's trials play 10^6 hands); the best point and the tree's own
# settings then run on held-out seeds 1-2 (2 trials each). The benchmark table
# (docs/benchmarks.md) uses seed 1000, apart from both.
scenario: gym:Blackjack-v1
tree: blackjack.json
episodes: 200000
trials_per_point: 2
seed: 0
sampler: tpe
startup_points: 5
batch: 2
objective: return
budget:
  points: 12
train_seeds: [0]
holdout_seeds: {from: 1, to: 2}
holdout_trials: 2
space:
  Stick or hit:
    alpha: {low: 0.001, high: 0.05, log: true}
    alphaSchedule: [constant, visits]
    alphaMin: {low: 0.0005, high: 0.01, log: true}
    epsilon: {low: 0.02, high: 0.3}
