# ALFRED navigation at map level (docs/worlds.md) with the improved FILM-style Fast Marching planner
# (adapters/film/fmm_backend.py: Table 1's "FILM-style FMM (improved)" row) in the FILM slot; FILM's own planner,
# exactly, is configs/alfred-nav-film.yaml.
# world.observability=full switches to the fully observed map; planner.exploration=frontier is FMM + frontier.
world:
  type: alfred_nav
  alfred_root: null  # $FILM_PIP_ALFRED_ROOT, else shared/alfred next to the checkout's folder
  observability: partial
planner:
  type: film_fmm
  exploration: random
  random_goal_every: 25
