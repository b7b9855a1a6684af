"""Files film-pip ships beside its code: ``configs/`` and the sample recordings ``tests/data/recordings``.

The rule, for a relative path given on the command line or in a config: where it does not exist from
the working directory, it is looked up in the checkout the package runs from (an editable install), then
in the install's ``<prefix>/share/film-pip/`` (a wheel copies both folders there, see ``setup.py``). So
``film-pip run configs/replay-pip.yaml`` works from any directory, with or without a checkout.
"""

from __future__ import annotations

import sys
from pathlib import Path

CHECKOUT = Path(__file__).resolve().parents[1]
SHARE = Path(sys.prefix) / "share" / "film-pip"


def shipped_path(path: str | Path) -> Path:
    """``path`` itself where it exists (or is absolute), else the shipped copy that exists, else ``path``."""
    p = Path(path)
    if p.is_absolute() or p.exists():
        return p
    for root in (CHECKOUT, SHARE):
        if (root / p).exists():
            return root / p
    return p
