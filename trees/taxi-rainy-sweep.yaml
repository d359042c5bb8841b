# b3py sweep trees/taxi-rainy-sweep.yaml --jobs 2
# Tune the shipped Taxi MAXQ tree for rainy Taxi (is_rainy=true: a move goes where it was meant
# 80 % of the time, to either side 10 % each): the learning composite "Where next?" and the step
# size and exploration of each of the four Navigate actions ("Drive to R"...), whose shipped
# α 1 suits deterministic moves only. 30 points of Optuna's TPE sampler, each scored by 2 trials
# of 3,000 episodes on training seed 0 (the greedy tree's exact return from the environment's
# start distribution, its policy read state by state and evaluated on the transition table);
# the best point and the tree's own settings then run on held-out seeds 1-3. The benchmark
# table (docs/benchmarks.md) uses seed 1000, apart from all of them.
scenario: gym:Taxi-v4,is_rainy=true
tree: taxi-maxq.json
episodes: 3000
trials_per_point: 2
seed: 0
sampler: tpe
startup_points: 10
batch: 2
objective: return
budget:
  points: 30
train_seeds: [0]
holdout_seeds: {from: 1, to: 3}
holdout_trials: 2
space:
  Where next?:
    alpha: {low: 0.02, high: 0.5, log: true}
    gamma: [0.99, 1.0]
    epsilon: {low: 0.02, high: 0.3}
  Drive to R:
    alpha: {low: 0.02, high: 1.0, log: true}
    epsilon: {low: 0.02, high: 0.3}
  Drive to G:
    alpha: {low: 0.02, high: 1.0, log: true}
    epsilon: {low: 0.02, high: 0.3}
  Drive to Y:
    alpha: {low: 0.02, high: 1.0, log: true}
    epsilon: {low: 0.02, high: 0.3}
  Drive to B:
    alpha: {low: 0.02, high: 1.0, log: true}
    epsilon: {low: 0.02, high: 0.3}
