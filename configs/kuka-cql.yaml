# Table 3's CQL row on the Kuka world (issue 33): d3rlpy's DiscreteCQL over pick-and-place moves
# (film_pip/planners/pick_place.py), reading the canvas's label ids and the one-hot constraint tokens that the
# BC and one-hot PIP rows read. Its data: the expert's moves of 12000 episodes drawn as kuka-onehot-ft1's
# (of every 9, 4 multi rearrange, 2 multi stack, 2 single rearrange, 1 single stack), with the expert's way
# back after one wrong move (data.offpath_states), each move the canvas before it.
# The "strong" network is this config's; the paper's appendix size: planner.size=paper.
# Train: film-pip train configs/kuka-cql.yaml  (at most 30 min on 2 CPU cores; it writes runs/kuka-cql/final,
# which is the shipped builtin:kuka-cql)
# Evaluate: film-pip eval configs/kuka-cql.yaml --episodes E.jsonl --output R.jsonl (world.task=rearrange for the other task)
world:
  type: kuka
  task: stack
  mode: multi
  instructions: onehot
  train_tasks: [stack, rearrange, rearrange]
  train_modes: [single, multi, multi]
planner:
  type: pick_place_cql
  checkpoint: builtin:kuka-cql
  size: strong
data:
  episodes: 12000
  seed: 2
  offpath_states: 1
train:
  output_dir: runs/kuka-cql
  max_steps: 2000
  batch_size: 64
  learning_rate: 0.001
  num_threads: 2
  eval_every: 1000
  eval_episodes: 16
