"""The CompILE multi-goal grid world (paper Sec. 3.2; docs/worlds.md)."""

from adapters.compile.env import CompileEnv, register_envs
from adapters.compile.world import CompileWorld, CompileWorldConfig

register_envs()

__all__ = ["CompileEnv", "CompileWorld", "CompileWorldConfig"]
