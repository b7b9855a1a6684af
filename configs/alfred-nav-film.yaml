# ALFRED navigation at map level (docs/worlds.md) with FILM's own planner in the FILM slot, action for
# action (adapters/film/film_exact.py; tests/test_film_exact.py replays scenarios recorded from FILM's code).
# It is Table 1's "FILM (FMM, exact)" row; configs/alfred-nav-fmm.yaml is the improved FILM-style planner.
# Evaluate: film-pip eval configs/alfred-nav-film.yaml --episodes E.jsonl --output R.jsonl
world:
  type: alfred_nav
  alfred_root: null  # $FILM_PIP_ALFRED_ROOT, else shared/alfred next to the checkout's folder
  observability: partial
planner:
  type: film_exact
  # FILM counts its steps over a whole ALFRED episode and skips its "planner broken" recovery at the
  # episode's first step only, where it then stops at once if the goal is out of reach (an object on
  # furniture, say). An episode here is one navigation subgoal; each plans as a subgoal after the first
  prior_steps: 1
