# kuka-si-ft2, the second of three fine-tuning rounds (the third, configs/kuka-si-ft3.yaml, is shipped):
# kuka-si-ft1 (configs/kuka-si-ft1.yaml) fine-tuned again on 12000 fresh episodes (data seed 3).
# Train: film-pip train configs/kuka-si-ft2.yaml  (32 min on 2 CPU cores). Over three seeds of 100
# multi-mode episodes it satisfies 98.7 % of the rearrange constraints (kuka-si-ft1 96.8, kuka-si 93.3)
# and 99.4 % of the stack ones (99.1, 97.2).
base: kuka-si-ft1.yaml
planner:
  checkpoint: builtin:kuka-si-ft2
data:
  seed: 3
train:
  output_dir: runs/kuka-si-ft2
  init_from: builtin:kuka-si-ft1
  learning_rate: 0.0002
