"""The one error type of the CAD bridge.

Every user-facing failure of `cadbridge` (a missing file, a DWG, a unitless drawing, an entity
out of the xy-plane, an unknown layer ...) is a `CadError` whose message is ONE line naming the
file and, where there is one, the DXF entity handle. Callers (the modeler, the CLI) print it as it is; no
traceback is needed to understand it.
"""

from __future__ import annotations

__all__ = ["CadError"]


class CadError(ValueError):
    """A drawing cannot be used as it is. The message is a single line (newlines are folded)."""

    def __init__(self, message: str):
        one_line = " ".join(str(message).split())
        super().__init__(one_line)
