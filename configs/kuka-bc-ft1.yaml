# kuka-bc-ft1: the BC baseline kuka-bc (configs/kuka-bc.yaml) fine-tuned on the same data as
# kuka-onehot-ft1 (configs/kuka-onehot-ft1.yaml), so the Table 3 rows compare planners that saw the same
# expert states: 12000 fresh episodes (data seed 2), of every 9 episodes 4 multi rearrange, 2 multi
# stack, 2 single rearrange and 1 single stack.
# Train: film-pip train configs/kuka-bc-ft1.yaml  (25 min on 2 CPU cores)
base: kuka-bc.yaml
planner:
  checkpoint: builtin:kuka-bc-ft1
world:
  train_tasks: [stack, rearrange, rearrange]
  train_modes: [single, multi, multi]
data:
  episodes: 12000
  seed: 2
train:
  output_dir: runs/kuka-bc-ft1
  init_from: builtin:kuka-bc
  max_steps: 2500
  learning_rate: 0.0002
  warmup_steps: 50
