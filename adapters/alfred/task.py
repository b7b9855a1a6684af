"""One ALFRED navigation episode being played on its map, and the FILM inputs it produces."""

from __future__ import annotations

import math

import numpy as np

from adapters.alfred.episodes import AlfredEpisode
from adapters.film.geometry import FILM_CELLS, Pose, heading_error
from adapters.alfred.scene import SceneMap
from adapters.alfred.visibility import CameraView, RayView
from mapping.canvas import CanvasLayers

SUCCESS_RADIUS_M = 1.5
SUCCESS_HEADING_DEG = 45.0


class AlfredNavTask:
    """The map-level rules (docs/worlds.md): MoveAhead only onto a free cell (else a collision, the agent stays),
    rotations by 90 degrees, FILM's LookDownUpLeft as three steps (look down, look up, turn left), and
    success = Stop within 1.5 m of the target, facing its quadrant."""

    def __init__(self, episode: AlfredEpisode, scene: SceneMap, observability: str = "partial",
                 view: CameraView | RayView | None = None):
        self.episode, self.scene = episode, scene
        self.observability = observability
        self.view = view or CameraView()
        self.pose = episode.start_pose
        self.poses: list[Pose] = [self.pose]
        self.actions: list[str] = []
        self.collisions = 0
        self.known_collisions = 0
        self.stopped = False
        self.target_cell = scene.frame.cell_of(episode.target.position.x, episode.target.position.z)
        size = scene.size
        self.observed = np.ones((size, size), bool) if observability == "full" else np.zeros((size, size), bool)
        self.visited = np.zeros((size, size), bool)
        self.seen_objects: set[tuple[str, tuple[int, int]]] = set()
        self._look()

    # -- state -----------------------------------------------------------------------------
    @property
    def cell(self) -> tuple[int, int]:
        return self.scene.frame.cell(self.pose.ix, self.pose.iz)

    @property
    def steps(self) -> int:
        return len(self.actions)

    @property
    def done(self) -> bool:
        return self.stopped or self.steps >= self.episode.max_steps

    def _look(self) -> None:
        cell = self.cell
        if self.scene.frame.inside(cell):
            self.visited[cell] = True
            if self.observability != "full":
                seen, objects = self.view.look(self.scene, cell, self.scene.frame.film_o(self.pose.rotation))
                self.observed |= seen
                self.seen_objects |= objects

    def distance_to_target(self, pose: Pose | None = None) -> float:
        pose = pose or self.pose
        t = self.episode.target.position
        return math.hypot(pose.x - t.x, pose.z - t.z)

    def at_goal(self, pose: Pose | None = None) -> bool:
        pose = pose or self.pose
        t = self.episode.target.position
        return (self.distance_to_target(pose) <= SUCCESS_RADIUS_M
                and heading_error(pose, t.x, t.z) <= SUCCESS_HEADING_DEG)

    @property
    def success(self) -> bool:
        return self.stopped and self.at_goal()

    # -- dynamics --------------------------------------------------------------------------
    def step(self, action: str) -> None:
        if self.done:
            raise RuntimeError(f"{self.episode.id}: step after the episode ended")
        if action == "Stop":
            self.stopped = True
        elif action == "MoveAhead":
            ahead = self.pose.ahead()
            if self.scene.is_free(ahead):
                self.pose = ahead
            else:
                self.collisions += 1
                cell = self.scene.frame.cell(ahead.ix, ahead.iz)
                # a move into a cell the agent's map already showed blocked: what psi must never command
                self.known_collisions += int(self.scene.frame.inside(cell) and bool(self.observed[cell]))
        elif action in ("RotateLeft", "RotateRight"):
            self.pose = self.pose.turned(action)
        elif action == "LookDownUpLeft":
            # FILM's look-around at a stop short of its goal: the camera down and up again (which moves
            # nothing on the map, but each is a step), then a left turn
            for look in ("LookDown", "LookUp")[: max(0, self.episode.max_steps - self.steps - 1)]:
                self.actions.append(look)
                self.poses.append(self.pose)
            self.pose, action = self.pose.turned("RotateLeft"), "RotateLeft"
        else:
            raise ValueError(f"unknown action {action!r}; one of MoveAhead, RotateLeft, RotateRight, LookDownUpLeft, "
                             "Stop")
        self.actions.append(action)
        self.poses.append(self.pose)
        self._look()

    # -- what the agent knows --------------------------------------------------------------
    def known_objects(self) -> list[tuple[str, tuple[int, int]]]:
        if self.observability == "full":
            return list(self.scene.objects)
        return [key for key in self.scene.objects if key in self.seen_objects]

    def target_found(self) -> bool:
        kind = self.episode.target.type
        return any(t == kind for t, _ in self.known_objects())

    def planner_inputs(self, categories: list[str]) -> dict:
        """FILM's ``planner_inputs`` at 5 cm (the 48 x 48 knowledge upsampled x5, for FILM's own FMM) and
        FILM's pose, with the 48 x 48 knowledge itself as ``canvas``."""
        up = lambda a: np.kron(a.astype(np.float32), np.ones((FILM_CELLS, FILM_CELLS), np.float32))  # noqa: E731
        obstacles = self.observed & ~self.scene.free
        # A non-free 25 cm cell is drawn as its centre 5 cm cell: ALFRED's reachable grid already keeps
        # the agent's radius off the furniture, so whole blocks plus FILM's own dilation would close
        # every one-cell corridor. After FILM's dilation the centres join into solid walls again.
        obstacle_map = np.zeros((self.scene.size * FILM_CELLS,) * 2, np.float32)
        obstacle_map[FILM_CELLS // 2::FILM_CELLS, FILM_CELLS // 2::FILM_CELLS] = obstacles
        size = self.scene.size * FILM_CELLS
        sem = np.zeros((len(categories), size, size), np.float32)
        index = {c: i for i, c in enumerate(categories)}
        goal = np.zeros((size, size), np.float32)
        layers = CanvasLayers(obstacles, self.observed.copy(), np.zeros((len(categories),) + obstacles.shape, bool))
        for kind, cell in self.known_objects():
            footprint = self._footprint(kind, cell)
            if kind in index:
                sem[index[kind]][footprint] = 1.0
                layers.semantic[index[kind]][cell] = True
            if kind == self.episode.target.type:
                goal[footprint] = 1.0
        r, c = self.cell
        half = FILM_CELLS // 2
        return {
            "map_pred": obstacle_map, "exp_pred": up(self.observed),
            "pose_pred": np.array([(c * FILM_CELLS + half) * 0.05, (r * FILM_CELLS + half) * 0.05,
                                   self.scene.frame.film_o(self.pose.rotation), 0, size, 0, size], np.float32),
            "goal": goal, "found_goal": int(goal.any()), "wait": False, "sem_map_pred": sem,
            "canvas": layers,  # the same map at the canvas' cells, for grid backends (no pooling back)
        }

    def _footprint(self, kind: str, cell: tuple[int, int]) -> tuple[slice, slice]:
        """An object's pixels on FILM's 5 cm map: 3 x 3 around its position, kept inside its 25 cm
        cell, so that the canvas (pooled x5) still holds it in exactly that cell while its centre
        tells which side of the cell it is on."""
        sr, sc = self.scene.sub_cells.get((kind, cell), (FILM_CELLS // 2, FILM_CELLS // 2))
        rows = slice(cell[0] * FILM_CELLS + max(sr - 1, 0), cell[0] * FILM_CELLS + min(sr + 2, FILM_CELLS))
        cols = slice(cell[1] * FILM_CELLS + max(sc - 1, 0), cell[1] * FILM_CELLS + min(sc + 2, FILM_CELLS))
        return rows, cols
