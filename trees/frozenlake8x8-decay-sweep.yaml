# b3py sweep trees/frozenlake8x8-decay-sweep.yaml --jobs 2
# The shipped FrozenLake 8x8 tree's learning action with a decaying exploration: ε falls
# linearly per decision (an episode is tens of decisions, 10,000 episodes some 10^5-10^6) to a
# floor; the step size constant or 1/visits down to a floor. 20 points of Optuna's TPE sampler,
# each scored by 4 trials of 10,000 episodes on training seed 0 (the greedy tree's exact
# return); the best point and the tree's own settings then run on held-out seeds 1-3 (4 trials
# each). trees/frozenlake8x8-sweep.yaml is the same search with a constant ε. The benchmark
# table (docs/benchmarks.md) uses seed 1000, apart from both.
scenario: gym:FrozenLake8x8-v1
tree: frozenlake8x8.json
episodes: 10000
trials_per_point: 4
seed: 0
sampler: tpe
startup_points: 8
batch: 2
objective: return
budget:
  points: 20
train_seeds: [0]
holdout_seeds: {from: 1, to: 3}
holdout_trials: 4
space:
  Move:
    alpha: {low: 0.01, high: 0.3, log: true}
    alphaSchedule: [constant, visits]
    alphaMin: {low: 0.002, high: 0.05, log: true}
    epsilon: {low: 0.2, high: 1.0}
    epsilonSchedule: [linear]
    epsilonDecay: {low: 0.0000005, high: 0.00001, log: true}
    epsilonMin: {low: 0.005, high: 0.1, log: true}
    gamma: [0.999, 1.0]
