"""The pybullet Kuka world: block stacking and rearrangement from language constraints (DESIGN.md 6.2)."""

from adapters.kuka.env import KukaEnv, register_envs

__all__ = ["KukaEnv", "register_envs"]

register_envs()
