"""ALFRED navigation from ALFRED's own data, at map level (DESIGN.md 6.3)."""
