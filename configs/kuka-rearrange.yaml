# Kuka block rearrangement (docs/worlds.md, paper Table 3) with the language planner (builtin:kuka-language):
# configs/kuka-stack.yaml with the rearrange task. kuka-stack.yaml's own world.task is rearrange already (its
# learning curve's cell, the hardest one), and every episode file is played with each episode's own task and
# mode, so the two evaluate alike; this one names the task for those who look for it.
# Evaluate: film-pip eval configs/kuka-rearrange.yaml --episodes E.jsonl --output R.jsonl
base: kuka-stack.yaml
world:
  task: rearrange
