"""Errors raised by the solver's public functions.

`SolverError` means the solver refuses its input or stopped on an instability it can name: a user
time step above the stable limit, a feature that is not available, an inconsistent `Model`. Its
message is one line saying what was wrong and what was expected.
"""

from __future__ import annotations

__all__ = ["SolverError"]


class SolverError(ValueError):
    """A solver input the engine cannot run (one-line message naming the quantity and the limit)."""
