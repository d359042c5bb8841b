# b3py sweep trees/fire-2-sweep.yaml --jobs 2
# Tune the learning rates and exploration of the paper's scenario 2 (its Table 2 tree): 24
# points of Optuna's TPE sampler, each scored by 10 trials on training seed 0; the best point is
# then run on held-out seeds 1-10 (30 trials each) against the tree's own settings.
scenario: fire-2
tree: fire-scenario-2.json     # relative to this file, or a tree shipped with b3py
iterations: 400
trials_per_point: 10
seed: 0
sampler: tpe
startup_points: 8
batch: 4                       # the result depends on this, not on --jobs or --cluster
objective: mean                # the mean of the three accuracies of the report's table
budget:
  points: 24
train_seeds: [0]
holdout_seeds: {from: 1, to: 10}
holdout_trials: 30
prune:
  every: 5                     # after 5 of a point's 10 trials, stop it if below the median
  startup_points: 8
space:
  Choose a behaviour:
    alpha: {low: 0.05, high: 0.9, log: true}
    epsilon: {low: 0.001, high: 0.1, log: true}
    gamma: [0.5, 0.9, 0.99]
  Use extinguisher:
    alpha: {low: 0.05, high: 0.9, log: true}
    epsilon: {low: 0.001, high: 0.1, log: true}
