# kuka-onehot-ft1: kuka-onehot (configs/kuka-stack-onehot.yaml) fine-tuned on 12000 fresh episodes (data
# seed 2) drawn as configs/kuka-stack.yaml draws them: of every 9 episodes 4 multi rearrange, 2 multi
# stack, 2 single rearrange and 1 single stack.
# Train: film-pip train configs/kuka-onehot-ft1.yaml  (21 min on 2 CPU cores)
base: kuka-stack-onehot.yaml
planner:
  checkpoint: builtin:kuka-onehot-ft1
world:
  train_tasks: [stack, rearrange, rearrange]
  train_modes: [single, multi, multi]
data:
  episodes: 12000
  seed: 2
train:
  output_dir: runs/kuka-onehot-ft1
  init_from: builtin:kuka-onehot
  learning_rate: 0.0002
  warmup_steps: 50
