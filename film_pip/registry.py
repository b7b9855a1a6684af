"""Name -> class registries filled from Python entry points.

A third-party package adds a planner, text encoder, world, detector or depth source with one line
in its own ``pyproject.toml``::

    [project.entry-points."film_pip.planners"]
    my_planner = "my_pkg.planner:MyPlanner"

Built-ins register the same way (see film-pip's own ``pyproject.toml``), so nothing is imported
by hand. ``Registry.register`` exists for tests and notebooks that define a class in place.
"""

from __future__ import annotations

from importlib.metadata import entry_points
from typing import Any, Generic, TypeVar

T = TypeVar("T")


class UnknownEntryError(KeyError):
    """A config named an entry that no installed package registers."""

    def __str__(self) -> str:  # KeyError quotes its message; show it plainly.
        return str(self.args[0])


class Registry(Generic[T]):
    def __init__(self, group: str):
        self.group = group
        self._classes: dict[str, Any] = {}
        self._entry_points: dict[str, Any] | None = None

    def _discover(self) -> dict[str, Any]:
        if self._entry_points is None:
            self._entry_points = {ep.name: ep for ep in entry_points(group=self.group)}
        return self._entry_points

    def register(self, name: str, cls: Any) -> Any:
        self._classes[name] = cls
        return cls

    def names(self) -> list[str]:
        return sorted(set(self._classes) | set(self._discover()))

    def get(self, name: str) -> Any:
        if name in self._classes:
            return self._classes[name]
        eps = self._discover()
        if name not in eps:
            raise UnknownEntryError(
                f"unknown {self.group.split('.')[-1].rstrip('s')} type {name!r}; "
                f"registered in '{self.group}': {', '.join(self.names()) or '(none)'}"
            )
        try:
            cls = eps[name].load()
        except ImportError as err:  # an optional dependency of that entry is missing
            missing = getattr(err, "name", None) or str(err)
            raise ImportError(
                f"{self.group} entry {name!r} needs {missing!r}: pip install {missing}"
            ) from err
        self._classes[name] = cls
        return cls

    def __contains__(self, name: str) -> bool:
        return name in self._classes or name in self._discover()


planners: Registry = Registry("film_pip.planners")
text_encoders: Registry = Registry("film_pip.text_encoders")
worlds: Registry = Registry("film_pip.worlds")
detectors: Registry = Registry("film_pip.detectors")
depth_sources: Registry = Registry("film_pip.depth")
