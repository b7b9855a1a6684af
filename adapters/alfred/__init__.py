"""ALFRED navigation from ALFRED's own data, at map level (docs/worlds.md)."""
