# kuka-si-ft1, the first of three fine-tuning rounds: kuka-si (trained by configs/kuka-stack-templates.yaml) on
# 12000 fresh episodes (both tasks, both modes; data seed 2, where kuka-si saw seed 1) at a lower rate.
# Train: film-pip train configs/kuka-si-ft1.yaml  (32 min on 2 CPU cores); the second round is
# configs/kuka-si-ft2.yaml, the third, shipped, configs/kuka-si-ft3.yaml. Over three seeds of 100 multi-mode episodes it satisfies
# 96.8 % of the rearrange constraints (kuka-si 93.3) and 99.1 % of the stack ones (97.2).
base: kuka-stack-templates.yaml
planner:
  checkpoint: builtin:kuka-si-ft1
data:
  episodes: 12000
  seed: 2
train:
  output_dir: runs/kuka-si-ft1
  init_from: builtin:kuka-si
  max_steps: 2500
  learning_rate: 0.0003
  warmup_steps: 50
  # kuka-si already reads its sentences: no regression warm-up this time
  regression_warmup_steps: 0
