# The main job: recorded egocentric episodes (pybullet replicas of ALFRED floor plans, docs/formats.md)
# through perception -> mapping -> the FILM planner slot with PIP. CPU, no services.
#   film-pip run configs/replay-pip.yaml            (results, summary and GIFs in runs/replay-pip/)
# configs/replay-fmm.yaml (or planner.type=fmm) swaps in Fast Marching and changes nothing else.
world:
  type: replica
  recordings: tests/data/recordings  # regenerate: see tests/data/recordings/README.md
  detector:
    type: replay  # ground-truth segmentation of the recording (FILM's GT perception setting)
  depth:
    type: sensor
  mapping:
    band: [0.15, 1.8]
    voxel: 0.025
    max_range: 5.0
  gif: true
planner:
  type: pip
  checkpoint: builtin:alfred-nav
  num_inference_steps: 5
  scheduler: ddim
