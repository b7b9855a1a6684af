"""An example film-pip plugin package (tests/test_plugins.py installs it)."""
