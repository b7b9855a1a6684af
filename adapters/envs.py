"""film-pip's Gymnasium environments, registered on import of this module:

    import gymnasium as gym
    env = gym.make("adapters.envs:film_pip/Kuka-v0")   # Gymnasium imports the module, then makes the id

Ids: ``film_pip/CompILE-MO1G-v0``, ``film_pip/CompILE-P-MO2G-v0`` and ``film_pip/Kuka-v0``.
"""

from adapters.compile.env import register_envs as _register_compile
from adapters.kuka.env import register_envs as _register_kuka

IDS = ("film_pip/CompILE-MO1G-v0", "film_pip/CompILE-P-MO2G-v0", "film_pip/Kuka-v0")

_register_compile()
_register_kuka()
