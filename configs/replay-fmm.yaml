# Recorded egocentric episodes (pybullet replicas of ALFRED floor plans, docs/formats.md)
# through perception -> mapping -> the FILM planner slot with Fast Marching, the baseline of configs/replay-pip.yaml:
# the same world, perception and mapping; only the planner differs.
#   film-pip run configs/replay-fmm.yaml   (in runs/replay-fmm/)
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
  type: fmm  # Fast Marching (scikit-fmm) on the same 48 x 48 canvas, in the same FILM slot
