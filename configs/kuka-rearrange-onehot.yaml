# Kuka block rearrangement (docs/worlds.md, paper Table 3) with PIP on one-hot constraints:
# configs/kuka-stack-onehot.yaml with the rearrange task, so the same shipped checkpoint (builtin:kuka-onehot-ft1).
# Evaluate: film-pip eval configs/kuka-rearrange-onehot.yaml --episodes E.jsonl --output R.jsonl
base: kuka-stack-onehot.yaml
world:
  task: rearrange
