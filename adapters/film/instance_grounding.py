"""Which instance of the goal type the words point at: the one beside the things they name.

ALFRED's steps tell the instance by what stands near it ("pick up the apple on the white table",
"the knife next to the sink"), and the text encoder's one vector per sentence barely tells two apples
apart. With several instances of the goal type on the map, ``named_instances`` scores each (a connected
part of the goal label) by how many of the types the words name lie within ``radius_cells`` of it, and
returns the instances with the top score, when that score is above 0 and not every instance has it.
The FILM slot gives them to PIP as the known goal channel (``PlanRequest.known_goal``), so that PIP
inpaints its path to them (``ArrivalConfig.ground_instances``); otherwise PIP chooses by itself.
"""

from __future__ import annotations

import re

import numpy as np
from scipy import ndimage

from adapters.film.arrival import EIGHT_CONNECTED
from adapters.film.conventions import humanize
from adapters.film.room_prior import NOT_OBJECTS
from film_pip.types import PlanRequest

GENERIC = {"top", "basin"}  # "counter top" is "the counter", "sink basin" is "the sink"


def text_words(text: str) -> set[str]:
    """The words of ``text``, lower case, a plural's s dropped ("apples" -> "apple")."""
    return {w[:-1] if len(w) > 3 and w.endswith("s") and not w.endswith("ss") else w
            for w in re.findall(r"[a-z]+", text.lower())}


def is_named(label: str, words: set[str]) -> bool:
    """A canvas label ("dining table") is named where one of its own words is ("the table")."""
    return bool((set(label.split()) - GENERIC) & words)


def named_instances(request: PlanRequest, goal_type: str, text: str, radius_cells: int = 4) -> np.ndarray | None:
    """(H, W) float, 1 on the instances of ``goal_type`` that have the most named types near them; None
    where fewer than two instances are on the map or the words tell none of them apart."""
    names = request.label_names
    goal_name = humanize(goal_type)
    if goal_name not in names:
        return None
    goal = request.labels == names.index(goal_name)
    parts, n = ndimage.label(goal, structure=EIGHT_CONNECTED)
    if n < 2:
        return None
    words = text_words(text) - set(goal_name.split())
    size = 2 * radius_cells + 1
    near_types = []
    for label in np.unique(request.labels):
        name = names[label]
        if name != goal_name and name not in NOT_OBJECTS and is_named(name, words):
            near_types.append(ndimage.binary_dilation(request.labels == label, np.ones((size, size), bool)))
    if not near_types:
        return None
    scores = np.array([sum(bool(near[parts == k].any()) for near in near_types) for k in range(1, n + 1)])
    best = scores.max()
    if best == 0 or (scores == best).all():
        return None
    return np.isin(parts, 1 + np.flatnonzero(scores == best)).astype(np.float32)
