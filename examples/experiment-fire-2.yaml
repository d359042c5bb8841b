# b3py trials examples/experiment-fire-2.yaml
# The paper's scenario 2 on the shipped tree, with the random baseline; the overrides set a
# learning node's properties by its title (here: the values the shipped tree already has).
scenario: fire-2
tree: fire-scenario-2.json     # relative to this file, or a tree shipped with b3py
trials: 30
iterations: 400
seed: 0
baseline: random
out: out/experiment-fire-2    # relative to this file, and inside its folder
overrides:
  Use extinguisher:
    epsilon: 0.005
