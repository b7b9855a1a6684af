# Table 2's TD3+BC baseline on CompILE P-MO2G (partial observability) (issue 33): d3rlpy's TD3PlusBC (a 2-D move direction, decoded to the nearest move) behind the planner slot
# (film_pip/planners/offline_rl.py), on every state of the expert episodes that PIP's
# configs/compile-p-mo2g.yaml draws its states from (same episodes and seed), and its 2 off-path
# rollouts per episode (a few random moves, then the expert from there).
# The "strong" network is this config's; the paper's appendix size: planner.size=paper.
# Train: film-pip train configs/td3bc-p-mo2g.yaml  (at most 30 min on 2 CPU cores; it writes runs/td3bc-p-mo2g/final, which is
# the shipped builtin:td3bc-p-mo2g)
# Evaluate: film-pip eval configs/td3bc-p-mo2g.yaml --episodes E.jsonl --output R.jsonl
base: compile-p-mo2g.yaml
planner:
  type: td3bc
  checkpoint: builtin:td3bc-p-mo2g
  size: strong
onthefly:
  # a policy answers one move at a time; a move into a known obstacle is refused, counted, and ends
  # the episode (a deterministic policy asked again would only say the same)
  replan_every: 1
  trigger: always
  retries: 0
train:
  output_dir: runs/td3bc-p-mo2g
  max_steps: 2000
  batch_size: 64
  learning_rate: 0.001
  num_threads: 2
  eval_every: 1000
  eval_episodes: 128
