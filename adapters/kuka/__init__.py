"""The pybullet Kuka world: block stacking and rearrangement from language constraints (docs/worlds.md)."""

from adapters.kuka.env import KukaEnv, register_envs

__all__ = ["KukaEnv", "register_envs"]

register_envs()
