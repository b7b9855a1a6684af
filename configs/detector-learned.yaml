# The replica's learned detector (issue 4): a small segmentation network trained on recorded replica
# frames of the ALFRED train split, to ship as builtin:replica-seg (perception/checkpoints/replica-seg; not
# shipped yet: this recipe reaches a map semantic mIoU of 0.32 against the 0.7 target, see benchmarks/NOTES.md).
#   film-pip train configs/detector-learned.yaml           (records its frames first; needs ../shared/alfred)
#   film-pip run configs/detector-learned.yaml world.detector.checkpoint=runs/replica-seg/final
world:
  type: replica
  recordings: tests/data/recordings  # held out: valid_unseen, never trained on
  detector:
    type: learned
    checkpoint: builtin:replica-seg
  depth:
    type: sensor
  detector_data:
    recordings: runs/replica-seg/recordings
    split: train
    episodes: 80
    max_actions: 30
    seed: 0
  gif: true
planner:
  type: pip
  checkpoint: builtin:alfred-nav
  num_inference_steps: 5
  scheduler: ddim
train:
  target: world
  output_dir: runs/replica-seg
  max_steps: 2500
  batch_size: 12
  learning_rate: 0.003
  checkpoint_every: 250
  log_every: 25
