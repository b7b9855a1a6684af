"""One Kuka episode being played: the scene, the sentences the planner sees, pick-and-place moves."""

from __future__ import annotations

from dataclasses import dataclass, field

from adapters.kuka.canvas import Cell, block_at, cell_of, level_of, support_at, table_cell, table_corner
from adapters.kuka.episodes import KukaEpisode
from adapters.kuka.expert import TABLE, next_move, table_spot
from adapters.kuka.metric import holds as pair_holds
from adapters.kuka.metric import satisfied
from adapters.kuka.psi import Waypoint, execute, pick_and_place
from adapters.kuka.sim import KukaScene


@dataclass
class MoveRecord:
    pick: Cell
    place: Cell
    block: str | None
    waypoints: list[Waypoint] = field(default_factory=list)


class KukaTask:
    """``move(pick_cell, place_cell)`` runs one pick-and-place through psi and the physics.

    The episode ends when every constraint holds or after ``max_moves`` moves (twice the
    constraints). In ``single`` mode the planner sees the sentence of the next constraint in build
    order, in ``multi`` mode all of them.
    """

    def __init__(self, episode: KukaEpisode, scene: KukaScene | None = None, ties: str = "colour"):
        self.episode = episode
        self.scene = scene or KukaScene()
        self.scene.reset(episode.blocks)
        self.moves: list[MoveRecord] = []
        self.max_moves = 2 * len(episode.constraints)
        self.build_order = episode.order(ties)

    # -- state ------------------------------------------------------------------------------
    def blocks(self) -> dict[str, tuple[float, float, float]]:
        return self.scene.block_positions()

    @property
    def satisfied(self) -> int:
        return satisfied(self.episode.constraints, self.blocks(), self.scene.held)

    @property
    def total(self) -> int:
        return len(self.episode.constraints)

    @property
    def done(self) -> bool:
        return self.satisfied == self.total or len(self.moves) >= self.max_moves

    def visible_constraints(self) -> list[tuple[str, str]]:
        """multi: every constraint; single: the next one in build order that does not hold yet."""
        if self.episode.mode == "multi":
            return list(self.episode.constraints)
        k = next((i for i, c in enumerate(self.build_order) if not self.holds(*c)), len(self.build_order) - 1)
        return [self.build_order[k]]

    def visible_instructions(self) -> list[str]:
        return [self.episode.instructions[self.episode.constraints.index(c)] for c in self.visible_constraints()]

    def holds(self, top: str, bottom: str) -> bool:
        """Whether [top, bottom] holds now (docs/worlds.md's rule)."""
        blocks = self.blocks()
        return pair_holds(blocks[top], blocks[bottom])

    # -- dynamics ---------------------------------------------------------------------------
    def move(self, pick: Cell, place: Cell) -> MoveRecord:
        """Pick the topmost cube at ``pick`` and set it on whatever stands at ``place``; where nothing
        does, down on the plane over ``place`` and the three cells after it (the cube covers 2 x 2
        cells). A pick cell with no cube wastes the move (the arm goes there and back)."""
        if self.done:
            raise RuntimeError(f"{self.episode.id}: move after the episode ended")
        blocks = self.blocks()
        name = block_at(blocks, pick)
        record = MoveRecord(tuple(pick), tuple(place), name)
        if name is not None:
            support = support_at(blocks, name, place)
            if support is not None:  # psi lines the cube up with the one it goes on
                target_xy, height = blocks[support][:2], level_of(blocks[support][2]) + 1
            else:
                target_xy, height = table_corner(place), 0
            record.waypoints = pick_and_place(blocks[name], target_xy, height)
            execute(self.scene, name, record.waypoints)
        self.moves.append(record)
        return record

    def result_line(self) -> dict:
        return {"id": self.episode.id,
                "final_blocks": {n: [round(v, 4) for v in xyz] for n, xyz in self.blocks().items()},
                "satisfied": self.satisfied, "total": self.total}


def expert_move(task: KukaTask) -> tuple[Cell, Cell]:
    """The scripted expert: ``next_move`` of the build order, as (pick cell, place cell)."""
    blocks = task.blocks()
    top, bottom = next_move(task.build_order, blocks)
    place = table_cell(*table_spot(blocks, top)) if bottom is TABLE else cell_of(*blocks[bottom][:2])
    return cell_of(*blocks[top][:2]), place
