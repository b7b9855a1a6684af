# Table 2's DT baseline on CompILE P-MO2G (partial observability) (issue 33): d3rlpy's DiscreteDecisionTransformer behind the planner slot
# (film_pip/planners/offline_rl.py), on every state of the expert episodes that PIP's
# configs/compile-p-mo2g.yaml draws its states from (same episodes and seed), and its 2 off-path
# rollouts per episode (a few random moves, then the expert from there).
# The "strong" network is this config's; the paper's appendix size: planner.size=paper.
# Train: film-pip train configs/dt-p-mo2g.yaml  (24.5 min on 2 CPU cores, 2026-12-22; it writes runs/dt-p-mo2g/final,
# which is the shipped builtin:dt-p-mo2g)
# Evaluate: film-pip eval configs/dt-p-mo2g.yaml --episodes E.jsonl --output R.jsonl
base: compile-p-mo2g.yaml
planner:
  type: dt
  checkpoint: builtin:dt-p-mo2g
  size: strong
  # 8 steps of history, not 20: each step reads the grid encoder once per step of context, and 3000
  # steps at 20 would not fit the 30-minute budget on the 2 cores
  context_size: 8
onthefly:
  # a policy answers one move at a time; a move into a known obstacle is refused, counted, and ends
  # the episode (a deterministic policy asked again would only say the same)
  replan_every: 1
  trigger: always
  retries: 0
  # the transformer reads the episode so far, carried from each plan to the next: never start afresh
  cold_on_target_seen: false
train:
  output_dir: runs/dt-p-mo2g
  # 2000 steps, set on time: the strong trunk read over 8 steps of context ran 1.35 s a step on one thread
  # beside another training, so 3000 steps would pass the 30-minute budget on the 2 cores. The paper-size
  # rows ran 3000 (train.max_steps=3000). d3rlpy's DT schedule counts tokens (warm-up over 10240, decay
  # over 30 M), so a run cut at 2000 is the run this budget makes.
  max_steps: 2000
  batch_size: 64
  learning_rate: 0.001
  num_threads: 2
  eval_every: 1000
  eval_episodes: 128
