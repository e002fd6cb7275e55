"""Sensors: counting lines fixed in the world frame.

A sensor is a line segment [x0, y0, x1, y1] [m], from the single LINE on a layer (``layer``) or given
directly (``line``). The engine records every seed centre that crosses it (time, seed, side); with
``remove = true`` (the default: a counted seed has left the meter) the seed then leaves the
simulation.
"""

from __future__ import annotations

import numpy as np

from modeler.checks import find_layer

__all__ = ["sensor_arrays"]


def sensor_arrays(sensors, drawing):
    """Sensor arrays of the Model.

    Args:
        sensors: validated `SensorSpec` list; drawing: the `cadbridge.Drawing`.

    Returns:
        (sensor_line (S, 4) float64 [m], sensor_remove (S,) bool, names tuple).
    """
    lines = np.zeros((len(sensors), 4))
    remove = np.zeros(len(sensors), dtype=bool)
    for i, s in enumerate(sensors):
        if s.line is not None:
            lines[i] = s.line
        else:
            seg = find_layer(drawing, s.layer).segments[0]
            lines[i] = [seg.p0[0], seg.p0[1], seg.p1[0], seg.p1[1]]
        remove[i] = bool(s.remove)
    return lines, remove, tuple(s.name for s in sensors)
