"""Only what pyproject.toml cannot say: the shipped configs and sample recordings as wheel data files.

``data_files`` wants one entry per folder, so they are listed from the trees here; a wheel installs them
under ``<prefix>/share/film-pip/`` where ``film_pip.shipped`` finds them.
"""

from pathlib import Path

from setuptools import setup

SHIPPED = ("configs", "tests/data/recordings")


def _data_files() -> list[tuple[str, list[str]]]:
    entries = []
    for top in SHIPPED:
        for folder in sorted({p.parent for p in Path(top).rglob("*") if p.is_file()}):
            files = sorted(str(p) for p in folder.iterdir() if p.is_file())
            entries.append((f"share/film-pip/{folder.as_posix()}", files))
    return entries


setup(data_files=_data_files())
