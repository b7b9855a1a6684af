"""film-pip: planning as inpainting (PIP) as a pluggable planner for FILM-style agents."""

__version__ = "0.1.0"
