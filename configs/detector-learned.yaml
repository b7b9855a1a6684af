# The replica's learned detector (issue 4): a small segmentation network trained on recorded replica
# frames of the ALFRED train split, shipped as builtin:replica-seg (perception/checkpoints/replica-seg):
# on the shipped valid_unseen recordings, object pixel mIoU 0.87 and map semantic mIoU 0.72 (replay
# perception: 0.76); see benchmarks/RESULTS.md.
#   film-pip train configs/detector-learned.yaml           (records 400 episodes first; needs the ALFRED data, README)
#   film-pip run configs/detector-learned.yaml              (the shipped recordings through it)
#   film-pip run configs/replay-pip.yaml world.detector.type=learned    (the same, from the main job's config)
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
    episodes: 400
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
  max_steps: 3000
  batch_size: 12
  learning_rate: 0.003
  checkpoint_every: 250
  log_every: 25
