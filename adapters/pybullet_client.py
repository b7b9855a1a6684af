"""One pybullet DIRECT client owned by one object (a Kuka scene, a replica scene)."""

from __future__ import annotations

import pybullet as p


class PybulletClient:
    def __init__(self) -> None:
        self.client: int | None = p.connect(p.DIRECT)

    def close(self) -> None:
        # pybullet reuses client ids: a second close (e.g. from __del__) must not disconnect a newer scene
        if self.client is not None and p.isConnected(self.client):
            p.disconnect(self.client)
        self.client = None

    def __del__(self):  # pragma: no cover - interpreter shutdown order varies
        try:
            self.close()
        except Exception:
            pass
