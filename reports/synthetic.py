"""A synthetic run directory with an analytic trajectory, for report benchmarks and tests.

Seeds fall freely from a grid (no contacts): for seed i,
    x_i(t) = x0_i,  y_i(t) = y0_i − g t²/2,  vx = 0,  vy = −g t,  theta_i(t) = theta0_i + w_i t,
alive until its centre passes the sensor line y = y_sensor, which it crosses at
t_i = sqrt(2 (y0_i − y_sensor) / g) (one event, then removed; the line is drawn left to
right, so a falling seed ends on its right: direction −1, as the engine reports it). A "wheel" part
(a full circle plus radial cell segments) turns at `wheel_rpm` about its centre and a fixed
"housing" part carries a segment and an elliptic arc, so every wall kind is exercised.

This writes through `RunWriter`, i.e. the same code path as a real run.
"""

from __future__ import annotations

import math

import numpy as np

from reports.run_io import RunWriter

__all__ = ["write_synthetic_run", "bench_animation", "G"]

G = 9.81  # [m/s^2]


def write_synthetic_run(
    path,
    *,
    n_seeds: int = 100,
    n_frames: int = 50,
    dt_frame: float = 0.01,
    shape=(3e-3, 2e-3, 2.5, 2.5),
    wheel_rpm: float = 30.0,
    cells: int = 12,
    forward_speed_kmh: float = 6.0,
    y_sensor: float = -0.12,
    overwrite: bool = False,
    finish: bool = True,
) -> dict:
    """Write the synthetic run (see the module docstring) to `path`.

    Args:
        n_seeds: N; n_frames: F frames at t = k·dt_frame [s].
        shape: (A m, B m, n1, n2) of every seed.
        wheel_rpm, cells, forward_speed_kmh: the wheel's motion and the report settings.
        y_sensor: height of the horizontal sensor line [m].
        finish: call `finish("finished")` at the end (False leaves it "running").
    Returns:
        dict with the arrays used: x0 (N,), y0 (N,), theta0 (N,), w (N,), t_cross (N,) [s]
        (inf when the seed never reaches the sensor within the run), times (F,).
    """
    n = int(n_seeds)
    side = max(1, int(math.ceil(math.sqrt(n))))
    ii = np.arange(n)
    pitch = 3.0 * max(shape[0], shape[1])
    x0 = (ii % side - 0.5 * (side - 1)) * pitch
    y0 = 0.02 + (ii // side) * pitch
    rng = np.random.default_rng(0)
    theta0 = rng.uniform(0.0, 2.0 * np.pi, n)
    w = rng.uniform(-5.0, 5.0, n)
    t_cross = np.sqrt(2.0 * (y0 - y_sensor) / G)

    wall_kind, wall_params, wall_part = [], [], []
    r = 0.06
    wall_kind.append(1)
    wall_params.append([0.0, -0.05, r, 0.0, 2.0 * np.pi, 0, 0, 0])
    wall_part.append(0)
    for k in range(cells):
        a = 2.0 * np.pi * k / cells
        wall_kind.append(0)
        wall_params.append([0.8 * r * np.cos(a), -0.05 + 0.8 * r * np.sin(a),
                            r * np.cos(a), -0.05 + r * np.sin(a), 0, 0, 0, 0])
        wall_part.append(0)
    wall_kind += [0, 2]
    wall_params += [
        [-0.09, -0.11, 0.09, -0.11, 0, 0, 0, 0],
        [0.0, -0.05, 0.085, 0.0, 0.8, np.pi, 2.0 * np.pi, 0],
    ]
    wall_part += [1, 1]
    centers = np.array([[0.0, -0.05], [0.0, 0.0]])
    omega_wheel = wheel_rpm * 2.0 * np.pi / 60.0

    writer = RunWriter(
        path,
        shape=np.tile(np.asarray(shape, dtype=np.float64), (n, 1)),
        kind=ii % 2,
        kind_names=["round", "flat"],
        wall_kind=np.array(wall_kind),
        wall_params=np.array(wall_params, dtype=np.float64),
        wall_part=np.array(wall_part),
        part_center=centers,
        part_names=["wheel", "housing"],
        sensor_line=np.array([[-0.1, y_sensor, 0.1, y_sensor]]),
        sensor_names=["outlet"],
        meta={
            "scene": {"name": "synthetic free fall", "drawing": "(none)"},
            "versions": {"seedsim": "synthetic"},
            "seed": 0,
            "dt": 1e-5,
            "steps": 0,
            "t_end": 0.0,
            "report": {
                "forward_speed_kmh": forward_speed_kmh,
                "cells": cells,
                "wheel_rpm": wheel_rpm,
                "formats": ["mp4", "gif"],
            },
        },
        overwrite=overwrite,
    )
    times = np.arange(n_frames) * dt_frame
    emitted = np.zeros(n, dtype=bool)
    for t in times:
        crossed = (t_cross <= t) & ~emitted
        rows = [(t_cross[i], i, 0, x0[i], y_sensor, 0.0, -G * t_cross[i], -1)
                for i in np.flatnonzero(crossed)]
        rows.sort()
        writer.append_events(rows)
        emitted |= crossed
        y = y0 - 0.5 * G * t * t
        pos = np.stack([x0, y], axis=1)
        vel = np.stack([np.zeros(n), np.full(n, -G * t)], axis=1)
        writer.append_frame(
            t, pos, theta0 + w * t, vel, w, ~emitted,
            part_angle=np.array([omega_wheel * t, 0.0]),
            part_offset=np.zeros((2, 2)),
        )
    if finish:
        writer.finish(
            "finished",
            steps=int(round(times[-1] / 1e-5)) if n_frames else 0,
            t_end=float(times[-1]) if n_frames else 0.0,
            timings={"loop_s": 1.0, "compile_s": 0.5},
            counters={"pp_fallbacks": 0, "pp_failures": 0, "wall_fallbacks": 0,
                      "wall_failures": 0, "removed_sensor": int(emitted.sum()),
                      "left_domain": 0, "born": n},
        )
    else:
        writer.close()
    t_cross = np.where(t_cross <= (times[-1] if n_frames else -1.0), t_cross, np.inf)
    return {"x0": x0, "y0": y0, "theta0": theta0, "w": w, "t_cross": t_cross, "times": times}


def bench_animation(n_seeds: int = 1000, n_frames: int = 300, size=(800, 600),
                    formats=("mp4",)) -> dict:
    """Render the synthetic run (n_seeds seeds, n_frames frames) and time it.

    Returns:
        {"frames", "seeds", "size", "formats", "seconds" (rendering + encoding wall time [s]),
        "ms_per_frame", "bytes" per format}.
    """
    import tempfile
    from pathlib import Path

    from reports.animate import write_animations

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "run"
        write_synthetic_run(path, n_seeds=n_seeds, n_frames=n_frames, dt_frame=0.0005)
        res = write_animations(path, formats=formats, size=size)
        return {
            "frames": res["frames"],
            "seeds": n_seeds,
            "size": list(size),
            "formats": list(formats),
            "seconds": res["seconds"],
            "ms_per_frame": 1000.0 * res["seconds"] / max(1, res["frames"]),
            "bytes": {f: Path(res[f]).stat().st_size for f in formats},
        }


if __name__ == "__main__":  # python -m reports.synthetic [seeds] [frames] [formats]
    import json
    import sys

    args = sys.argv[1:]
    out = bench_animation(
        n_seeds=int(args[0]) if len(args) > 0 else 1000,
        n_frames=int(args[1]) if len(args) > 1 else 300,
        formats=tuple(args[2].split(",")) if len(args) > 2 else ("mp4",),
    )
    print(json.dumps(out, indent=2))
