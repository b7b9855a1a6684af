# Table 2's IQL baseline on CompILE P-MO2G (partial observability) (issue 33): d3rlpy's IQL (a 2-D move direction, decoded to the nearest move) behind the planner slot
# (film_pip/planners/offline_rl.py), on every state of the expert episodes that PIP's
# configs/compile-p-mo2g.yaml draws its states from (same episodes and seed), and its 2 off-path
# rollouts per episode (a few random moves, then the expert from there).
# The "strong" network is this config's; the paper's appendix size: planner.size=paper.
# Train: film-pip train configs/iql-p-mo2g.yaml  (at most 30 min on 2 CPU cores; it writes runs/iql-p-mo2g/final, which is
# the shipped builtin:iql-p-mo2g)
# Evaluate: film-pip eval configs/iql-p-mo2g.yaml --episodes E.jsonl --output R.jsonl
base: compile-p-mo2g.yaml
planner:
  type: iql
  checkpoint: builtin:iql-p-mo2g
  size: strong
onthefly:
  # a policy answers one move at a time; a move into a known obstacle is refused, counted, and ends
  # the episode (a deterministic policy asked again would only say the same)
  replan_every: 1
  trigger: always
  retries: 0
train:
  output_dir: runs/iql-p-mo2g
  # 2000 steps, set on time: 3000 steps of the strong actor-critic took 40 min beside other trainings on
  # MO1G, past the 30-minute budget on the 2 cores; 2000 took 25.6 min. d3rlpy's IQL learning rates are
  # constant, so a run cut at its checkpoint-2000 is the run this budget makes. The MO1G paper-size row
  # ran 3000 steps (train.max_steps=3000); the P-MO2G one ran these 2000.
  max_steps: 2000
  batch_size: 64
  learning_rate: 0.001
  num_threads: 2
  eval_every: 1000
  eval_episodes: 128
