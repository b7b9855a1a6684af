# Kuka block rearrangement (docs/worlds.md, paper Table 3) with PIP on simple instructions ("SI"):
# configs/kuka-stack.yaml with the rearrange task, so the same shipped checkpoint (builtin:kuka-si-ft3).
# Evaluate: film-pip eval configs/kuka-rearrange.yaml --episodes E.jsonl --output R.jsonl
base: kuka-stack.yaml
world:
  task: rearrange
