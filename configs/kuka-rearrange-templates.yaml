# Kuka block rearrangement with PIP trained on the two templates only (the paper's protocol):
# configs/kuka-stack-templates.yaml with the rearrange task, the same checkpoint (builtin:kuka-si).
base: kuka-stack-templates.yaml
world:
  task: rearrange
