"""Perception: frame -> detections and metric depth. Registries ``film_pip.detectors`` and
``film_pip.depth``; a user's package adds a module through an entry point."""

from perception.base import DepthSource, Detections, Detector

__all__ = ["DepthSource", "Detections", "Detector"]
