"""The one error type of the modeler.

Every problem with a scene file (TOML syntax, an unknown or missing key, a wrong type, a value out
of range, a reference to an undefined material / seed / part / layer, a feed region too small for its
seeds, a time step above the stable limit ...) raises `SceneError` with ONE line of text that names
the file, the key path and what was expected, e.g.::

    scene.toml: parts.wheel.motion.rpm: expected a number, got "fast"

Callers (the CLI, the sweep runner) print the message as it is.
"""

from __future__ import annotations

__all__ = ["SceneError"]


class SceneError(ValueError):
    """A scene cannot be used as written. The message is a single line (newlines are folded)."""

    def __init__(self, message: str):
        super().__init__(" ".join(str(message).split()))
