"""psi, the inverse dynamics: a painted plan plus the agent's state -> admissible actions."""

from film_pip.psi.grid4 import PsiResult, trace_grid4

__all__ = ["PsiResult", "trace_grid4"]
