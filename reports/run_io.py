"""The run directory: the one module that writes and reads its format (ARCHITECTURE.md §4).

A run directory holds

    run.json         status ("running", "finished", "interrupted", "failed"), message, and the
                     run's metadata (scene, versions, seed, dt, steps, t_end, timings, counters,
                     report settings) — written atomically (tmp file + os.replace).
    trajectory.h5    frame datasets, one row per output frame, appended and flushed as computed:
                     t (F,) [s]; x, y, theta, vx, vy, omega (F, N) [m, m, rad, m/s, m/s, rad/s];
                     alive (F, N) uint8; part_angle (F, P) [rad]; part_offset (F, P, 2) [m].
                     Static datasets: shape (N, 4) [A m, B m, n1, n2], kind (N,) int64,
                     wall_kind (W,) int64, wall_params (W, 8), wall_part (W,) int64,
                     part_center (P, 2) [m], sensor_line (S, 4) [m]. Attributes kind_names,
                     part_names, sensor_names: JSON lists of strings.
    events.csv       time,particle,sensor,x,y,vx,vy,direction — one row per sensor crossing,
                     appended and flushed as it happens; direction +1 / -1 by the side crossed to.
    checkpoint.npz   the engine's state dict at the last checkpoint (atomic replace), plus the
                     private keys __checkpoint_t__ [s], __checkpoint_frames__,
                     __checkpoint_events__.

Interruption safety: every frame is written to all frame datasets first and to `t` last, then the
file is flushed; readers take the frame count from `t`, so a process killed mid-frame leaves a
readable file whose last complete frame is the last one counted. A partial last line of
events.csv (killed mid-write) is ignored by the reader.

Resume: `RunWriter.reopen(path)` truncates frames and events later than the checkpoint time and
continues appending. A frame whose time equals the last stored frame's time replaces it, so an
engine that re-emits its starting frame after a resume does not duplicate it.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
import os
import shutil
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterable, Iterator, NamedTuple

import numpy as np

from reports import ReportError

__all__ = [
    "RunWriter",
    "RunDir",
    "Frame",
    "open_run",
    "RUN_JSON",
    "TRAJECTORY",
    "EVENTS",
    "CHECKPOINT",
    "STATUSES",
    "EVENT_FIELDS",
    "EVENT_DTYPE",
    "write_json_atomic",
    "atomic_text",
    "to_jsonable",
    "stopped_early",
]

RUN_JSON = "run.json"
TRAJECTORY = "trajectory.h5"
EVENTS = "events.csv"
CHECKPOINT = "checkpoint.npz"
FORMAT_NAME = "seedsim-run"
FORMAT_VERSION = 1
STATUSES = ("running", "finished", "interrupted", "failed")

EVENT_FIELDS = ("time", "particle", "sensor", "x", "y", "vx", "vy", "direction")
EVENT_DTYPE = np.dtype(
    [
        ("time", "f8"),
        ("particle", "i8"),
        ("sensor", "i8"),
        ("x", "f8"),
        ("y", "f8"),
        ("vx", "f8"),
        ("vy", "f8"),
        ("direction", "i8"),
    ]
)
EVENTS_HEADER = ",".join(EVENT_FIELDS)

_PER_PARTICLE = ("x", "y", "theta", "vx", "vy", "omega", "alive")
_FRAME_SETS = _PER_PARTICLE + ("part_angle", "part_offset")  # `t` is written last
_STATIC_SETS = (
    "shape",
    "kind",
    "wall_kind",
    "wall_params",
    "wall_part",
    "part_center",
    "sensor_line",
)
# Two frames closer in time than this (relative to max(1 s, |t|)) are the same frame.
TIME_TOL = 1e-12
# Target HDF5 chunk size for the (F, N) datasets [bytes]: a few frames per chunk.
_CHUNK_BYTES = 1 << 16
_CKPT_PRIVATE = ("__checkpoint_t__", "__checkpoint_frames__", "__checkpoint_events__")


class Frame(NamedTuple):
    """One output frame, in the original particle indexing (N particles, P parts).

    t: float [s]; pos: (N, 2) float64 [m]; theta: (N,) float64 [rad]; vel: (N, 2) float64 [m/s];
    omega: (N,) float64 [rad/s]; alive: (N,) bool; part_angle: (P,) float64 [rad];
    part_offset: (P, 2) float64 [m]; index: int, the frame's index in the file.
    """

    t: float
    pos: np.ndarray
    theta: np.ndarray
    vel: np.ndarray
    omega: np.ndarray
    alive: np.ndarray
    part_angle: np.ndarray
    part_offset: np.ndarray
    index: int = 0


# --------------------------------------------------------------------------- JSON helpers


def to_jsonable(value: Any) -> Any:
    """Convert numpy scalars/arrays, tuples, Paths and non-finite floats (→ None) to plain JSON."""
    if isinstance(value, dict):
        return {str(k): to_jsonable(v) for k, v in value.items()}
    if isinstance(value, (list, tuple)):
        return [to_jsonable(v) for v in value]
    if isinstance(value, np.ndarray):
        return to_jsonable(value.tolist())
    if isinstance(value, (np.bool_, bool)):
        return bool(value)
    if isinstance(value, (np.integer, int)):
        return int(value)
    if isinstance(value, (np.floating, float)):
        f = float(value)
        return f if math.isfinite(f) else None
    if isinstance(value, Path):
        return str(value)
    if value is None or isinstance(value, str):
        return value
    return str(value)


@contextmanager
def atomic_text(path: Path | str, *, encoding: str = "utf-8", fsync: bool = False):
    """A text file handle whose content becomes `path` only when the block ends without error
    (tmp file in the same directory + os.replace): a write cut off by Ctrl-C, an error or a full
    disk leaves the old file or none, never half of a new one, and no tmp file behind."""
    path = Path(path)
    tmp = path.with_name(path.name + ".tmp")
    try:
        with open(tmp, "w", encoding=encoding) as fh:
            yield fh
            if fsync:
                fh.flush()
                os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def stopped_early(meta: dict) -> bool:
    """Whether a run that says ``finished`` stopped before its duration (at --max-steps): its
    checkpoint is at the stop, so --resume continues it to the end. meta: run.json."""
    try:
        return float(meta.get("t_end") or 0.0) < (float(meta.get("duration") or 0.0)
                                                  - 0.5 * float(meta.get("dt") or 0.0))
    except (TypeError, ValueError):
        return False


#: what held a jammed seed (run.json ``jams[].kind``, `solver.engine.JAM_PINCH` ...), in order
JAM_KINDS = ("between parts", "against one part", "between seeds")


def jam_counts(jams) -> dict:
    """{kind: count} over `JAM_KINDS` of run.json's ``jams`` (a list of dicts); a run written
    before jams had a ``kind`` is judged by the parts each touched (two, one, none)."""
    out = dict.fromkeys(JAM_KINDS, 0)
    for j in jams or ():
        kind = j.get("kind") if isinstance(j, dict) else None
        if kind not in out:
            parts = j.get("parts") if isinstance(j, dict) else None
            kind = JAM_KINDS[2 - min(2, len(parts or ()))]
        out[kind] += 1
    return out


def jam_summary(jams) -> str:
    """"3 between parts, 1 against one part" over the kinds that occur (run.json ``jams``)."""
    return ", ".join(f"{n} {k}" for k, n in jam_counts(jams).items() if n)


def write_json_atomic(path: Path | str, data: dict) -> None:
    """Write `data` as JSON to `path` atomically (`atomic_text`, synced to disk).

    Non-finite floats become null (the file is strict JSON)."""
    text = json.dumps(to_jsonable(data), indent=2, ensure_ascii=False, allow_nan=False)
    with atomic_text(path, fsync=True) as fh:
        fh.write(text + "\n")


def _read_json(path: Path) -> dict:
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ReportError(f"{path.parent}: not a run directory (no {path.name})") from None
    except OSError as exc:
        raise ReportError(f"{path}: unreadable ({exc.strerror})") from None
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ReportError(
            f"{path}: corrupt JSON ({exc.msg} at line {exc.lineno}, column {exc.colno})"
        ) from None
    if not isinstance(data, dict):
        raise ReportError(f"{path}: expected a JSON object, got {type(data).__name__}")
    return data


def _now() -> str:
    return _dt.datetime.now(_dt.timezone.utc).isoformat(timespec="seconds")


def _time_tol(t: float) -> float:
    return TIME_TOL * max(1.0, abs(t))


# --------------------------------------------------------------------------- events.csv


def _format_event(row) -> str:
    if len(row) != 8:
        raise ValueError(
            f"event row {tuple(row)!r}: expected 8 values "
            "(time, particle, sensor, x, y, vx, vy, direction)"
        )
    t, p, s, x, y, vx, vy, d = row
    return (
        f"{float(t)!r},{int(p)},{int(s)},{float(x)!r},{float(y)!r},"
        f"{float(vx)!r},{float(vy)!r},{int(d)}\n"
    )


def _parse_events(path: Path) -> np.ndarray:
    """Read events.csv into a structured array of EVENT_DTYPE (file order)."""
    try:
        text = path.read_text(encoding="utf-8")
    except FileNotFoundError:
        raise ReportError(f"{path}: missing (expected the run's sensor events)") from None
    lines = text.split("\n")
    if not lines or lines[0].strip() != EVENTS_HEADER:
        raise ReportError(f"{path}: bad header, expected '{EVENTS_HEADER}'")
    body = lines[1:]
    # The text after the last newline is a partial row if the writer was killed mid-write.
    complete = body[:-1] if body else []
    rows = []
    for lineno, line in enumerate(complete, start=2):
        if not line.strip():
            continue
        parts = line.split(",")
        if len(parts) != 8:
            raise ReportError(f"{path}: line {lineno}: expected 8 comma-separated values")
        try:
            rows.append(
                (
                    float(parts[0]),
                    int(parts[1]),
                    int(parts[2]),
                    float(parts[3]),
                    float(parts[4]),
                    float(parts[5]),
                    float(parts[6]),
                    int(parts[7]),
                )
            )
        except ValueError:
            raise ReportError(f"{path}: line {lineno}: not a number in '{line}'") from None
    return np.array(rows, dtype=EVENT_DTYPE)


# --------------------------------------------------------------------------- writer


def _as(arr, dtype, shape_tail: tuple, name: str) -> np.ndarray:
    a = np.ascontiguousarray(arr, dtype=dtype)
    if a.ndim != 1 + len(shape_tail) or tuple(a.shape[1:]) != shape_tail:
        want = "(n, " + ", ".join(str(s) for s in shape_tail) + ")" if shape_tail else "(n,)"
        raise ValueError(f"RunWriter: {name} has shape {a.shape}, expected {want}")
    return a


class RunWriter:
    """Write a run directory while a simulation runs (see the module docstring for the format).

    Args:
        path: the run directory; created if needed. An existing non-empty directory is refused
            unless `overwrite=True` (and then only if it is a run directory: it has run.json).
        shape: (N, 4) float64 [A m, B m, n1, n2] per particle.
        kind: (N,) int64 seed-kind index; kind_names: names per kind index.
        wall_kind: (W,) int64 (solver.model.WALL_*); wall_params: (W, 8) float64 in the part's
            frame at t = 0; wall_part: (W,) int64 part index.
        part_center: (P, 2) float64 [m]; part_names: P names.
        sensor_line: (S, 4) float64 [m] [x0, y0, x1, y1]; sensor_names: S names.
        meta: JSON-serialisable run metadata (scene, versions, seed, dt, report, …) for run.json.
        overwrite: replace an existing run directory.

    Attributes after `reopen`: `resume_state` (the checkpoint dict) and `resume_t` [s].
    """

    def __init__(
        self,
        path,
        *,
        shape,
        kind,
        kind_names=(),
        wall_kind,
        wall_params,
        wall_part,
        part_center,
        part_names=(),
        sensor_line,
        sensor_names=(),
        meta: dict | None = None,
        overwrite: bool = False,
        _reopen: bool = False,
    ):
        import h5py

        self.path = Path(path)
        self.resume_state: dict | None = None
        self.resume_t: float | None = None
        self._finished = False
        if _reopen:
            return
        if self.path.exists() and not self.path.is_dir():
            raise FileExistsError(f"{self.path}: exists and is not a directory")
        if self.path.is_dir() and any(self.path.iterdir()):
            if not overwrite:
                raise FileExistsError(
                    f"{self.path}: run directory exists and is not empty "
                    "(pass overwrite=True / --overwrite to replace it, or --resume to continue)"
                )
            if not (self.path / RUN_JSON).exists():
                raise FileExistsError(
                    f"{self.path}: not empty and not a run directory (no {RUN_JSON}); "
                    "refusing to delete it"
                )
            shutil.rmtree(self.path)
        self.path.mkdir(parents=True, exist_ok=True)

        shape = _as(shape, np.float64, (4,), "shape")
        n = shape.shape[0]
        kind = _as(kind, np.int64, (), "kind")
        wall_params = _as(wall_params, np.float64, (8,), "wall_params")
        w = wall_params.shape[0]
        wall_kind = _as(wall_kind, np.int64, (), "wall_kind")
        wall_part = _as(wall_part, np.int64, (), "wall_part")
        part_center = _as(part_center, np.float64, (2,), "part_center")
        p = part_center.shape[0]
        sensor_line = _as(sensor_line, np.float64, (4,), "sensor_line")
        for name, arr, m in (
            ("kind", kind, n),
            ("wall_kind", wall_kind, w),
            ("wall_part", wall_part, w),
        ):
            if arr.shape[0] != m:
                raise ValueError(f"RunWriter: {name} has {arr.shape[0]} rows, expected {m}")
        if w and (wall_part.min() < 0 or wall_part.max() >= p):
            raise ValueError(f"RunWriter: wall_part must index the {p} parts")
        self.n_particles, self.n_parts = n, p

        self.meta = {
            "format": FORMAT_NAME,
            "format_version": FORMAT_VERSION,
            "status": "running",
            "message": "",
            "created": _now(),
        }
        for key, value in (meta or {}).items():
            if key not in ("status", "message", "format", "format_version"):
                self.meta[key] = value
        self.meta["n_frames"] = 0
        self.meta["n_events"] = 0
        write_json_atomic(self.path / RUN_JSON, self.meta)

        h5 = h5py.File(self.path / TRAJECTORY, "w")
        rows = int(np.clip(_CHUNK_BYTES // (8 * max(n, 1)), 1, 256))
        h5.create_dataset("t", shape=(0,), maxshape=(None,), dtype="f8", chunks=(256,))
        for name in _PER_PARTICLE:
            h5.create_dataset(
                name,
                shape=(0, n),
                maxshape=(None, None),
                dtype="u1" if name == "alive" else "f8",
                chunks=(rows, max(n, 1)),
            )
        h5.create_dataset(
            "part_angle", shape=(0, p), maxshape=(None, None), dtype="f8", chunks=(64, max(p, 1))
        )
        h5.create_dataset(
            "part_offset",
            shape=(0, p, 2),
            maxshape=(None, None, 2),
            dtype="f8",
            chunks=(64, max(p, 1), 2),
        )
        for name, arr in (
            ("shape", shape),
            ("kind", kind),
            ("wall_kind", wall_kind),
            ("wall_params", wall_params),
            ("wall_part", wall_part),
            ("part_center", part_center),
            ("sensor_line", sensor_line),
        ):
            h5.create_dataset(name, data=arr)
        h5.attrs["kind_names"] = json.dumps([str(s) for s in kind_names])
        h5.attrs["part_names"] = json.dumps([str(s) for s in part_names])
        h5.attrs["sensor_names"] = json.dumps([str(s) for s in sensor_names])
        h5.attrs["format_version"] = FORMAT_VERSION
        h5.flush()
        self._h5 = h5
        self.n_frames = 0
        self._last_t: float | None = None

        with open(self.path / EVENTS, "w", encoding="utf-8") as fh:
            fh.write(EVENTS_HEADER + "\n")
        self._events = open(self.path / EVENTS, "a", encoding="utf-8")
        self.n_events = 0

    @classmethod
    def from_model(cls, path, model, *, meta: dict | None = None,
                   overwrite: bool = False) -> "RunWriter":
        """A writer for a `solver.model.Model` (duck-typed: any object with its fields shape,
        kind, kind_names, wall_kind, wall_params, wall_part, part_center, part_names,
        sensor_line, sensor_names)."""
        return cls(
            path,
            shape=model.shape,
            kind=model.kind,
            kind_names=tuple(getattr(model, "kind_names", ()) or ()),
            wall_kind=model.wall_kind,
            wall_params=model.wall_params,
            wall_part=model.wall_part,
            part_center=model.part_center,
            part_names=tuple(getattr(model, "part_names", ()) or ()),
            sensor_line=model.sensor_line,
            sensor_names=tuple(getattr(model, "sensor_names", ()) or ()),
            meta=meta,
            overwrite=overwrite,
        )

    def on_frame(self, frame, checkpoint: bool = True) -> None:
        """Engine callback: append `frame` (fields t, pos, theta, vel, omega, alive, part_angle,
        part_offset) and, if `checkpoint` and the frame carries a `state` dict, save it as the
        checkpoint at the frame's time."""
        self.append_frame(frame.t, frame.pos, frame.theta, frame.vel, frame.omega, frame.alive,
                          frame.part_angle, frame.part_offset)
        state = getattr(frame, "state", None)
        if checkpoint and state is not None:
            self.save_checkpoint(state, t=frame.t)

    def on_events(self, rows) -> None:
        """Engine callback: append sensor-crossing rows (see `append_events`)."""
        self.append_events(rows)

    # ------------------------------------------------------------------ resume

    @classmethod
    def reopen(cls, path) -> "RunWriter":
        """Reopen a run directory to continue a run from its checkpoint.

        Frames with t > checkpoint time and events with time > checkpoint time are dropped
        (the resumed engine recomputes them). Sets status back to "running".

        Returns:
            the writer, with `resume_state` (dict of arrays, the engine's checkpoint) and
            `resume_t` [s].

        Raises:
            ReportError: no run directory, no checkpoint, or an unreadable trajectory.
        """
        import h5py

        path = Path(path)
        meta = _read_json(path / RUN_JSON)
        ckpt_path = path / CHECKPOINT
        if not ckpt_path.exists():
            raise ReportError(f"{path}: no {CHECKPOINT} to resume from")
        state, t_c = _load_checkpoint(ckpt_path)
        if t_c is None:
            raise ReportError(f"{ckpt_path}: has no __checkpoint_t__ (not written by RunWriter)")
        check = RunDir(path)  # a damaged trajectory is named here, before anything is changed
        try:
            check._file()
        finally:
            check.close()
        self = cls(path, shape=None, kind=None, wall_kind=None, wall_params=None,
                   wall_part=None, part_center=None, sensor_line=None, _reopen=True)
        try:
            h5 = h5py.File(path / TRAJECTORY, "r+")
        except (OSError, FileNotFoundError) as exc:
            raise ReportError(f"{path / TRAJECTORY}: cannot reopen for resume ({exc})") from None
        t = h5["t"][:]
        keep = int(np.count_nonzero(t <= t_c + _time_tol(t_c)))
        for name in _FRAME_SETS + ("t",):
            ds = h5[name]
            ds.resize(keep, axis=0)
        h5.flush()
        self._h5 = h5
        self.n_particles = int(h5["shape"].shape[0])
        self.n_parts = int(h5["part_center"].shape[0])
        self.n_frames = keep
        self._last_t = float(t[keep - 1]) if keep else None

        ev_path = path / EVENTS
        events = _parse_events(ev_path) if ev_path.exists() else np.zeros(0, EVENT_DTYPE)
        events = events[events["time"] <= t_c + _time_tol(t_c)]
        tmp = ev_path.with_name(EVENTS + ".tmp")
        with open(tmp, "w", encoding="utf-8") as fh:
            fh.write(EVENTS_HEADER + "\n")
            for row in events:
                fh.write(_format_event(tuple(row)))
        os.replace(tmp, ev_path)
        self._events = open(ev_path, "a", encoding="utf-8")
        self.n_events = int(events.shape[0])

        meta["status"] = "running"
        meta["message"] = ""
        meta.setdefault("resumed", []).append({"at": _now(), "from_t": t_c})
        meta["n_frames"] = self.n_frames
        meta["n_events"] = self.n_events
        self.meta = meta
        write_json_atomic(path / RUN_JSON, meta)
        self.resume_state = state
        self.resume_t = t_c
        return self

    # ------------------------------------------------------------------ appending

    def append_frame(self, t, pos, theta, vel, omega, alive, part_angle, part_offset) -> None:
        """Append one frame and flush.

        Args:
            t: float [s], not earlier than the last frame; equal to it → replaces the last frame.
            pos: (N, 2) float64 [m]; theta: (N,) [rad]; vel: (N, 2) [m/s]; omega: (N,) [rad/s];
            alive: (N,) bool; part_angle: (P,) [rad]; part_offset: (P, 2) [m].
        """
        self._check_open()
        n, p = self.n_particles, self.n_parts
        t = float(t)
        pos = np.asarray(pos, dtype=np.float64).reshape(n, 2)
        vel = np.asarray(vel, dtype=np.float64).reshape(n, 2)
        theta = np.asarray(theta, dtype=np.float64).reshape(n)
        omega = np.asarray(omega, dtype=np.float64).reshape(n)
        alive = np.asarray(alive).reshape(n).astype(np.uint8)
        part_angle = np.asarray(part_angle, dtype=np.float64).reshape(p)
        part_offset = np.asarray(part_offset, dtype=np.float64).reshape(p, 2)
        if not math.isfinite(t):
            raise ValueError(f"append_frame: t = {t} is not finite")
        i = self.n_frames
        if self._last_t is not None:
            if t < self._last_t - _time_tol(t):
                raise ValueError(
                    f"append_frame: t = {t!r} s is earlier than the last frame ({self._last_t!r} s)"
                )
            if abs(t - self._last_t) <= _time_tol(t):
                i = self.n_frames - 1  # same time: replace the last frame
        h5 = self._h5
        values = {
            "x": pos[:, 0],
            "y": pos[:, 1],
            "theta": theta,
            "vx": vel[:, 0],
            "vy": vel[:, 1],
            "omega": omega,
            "alive": alive,
            "part_angle": part_angle,
            "part_offset": part_offset,
        }
        for name in _FRAME_SETS:
            ds = h5[name]
            if ds.shape[0] < i + 1:
                ds.resize(i + 1, axis=0)
            ds[i] = values[name]
        ds = h5["t"]  # the commit marker: written last
        if ds.shape[0] < i + 1:
            ds.resize(i + 1, axis=0)
        ds[i] = t
        h5.flush()
        self.n_frames = i + 1
        self._last_t = t

    def append_events(self, rows: Iterable) -> None:
        """Append sensor-crossing rows `(time [s], particle, sensor, x [m], y [m], vx [m/s],
        vy [m/s], direction ±1)` to events.csv and flush. A structured array of EVENT_DTYPE
        is accepted too."""
        self._check_open()
        lines = [_format_event(tuple(r)) for r in rows]
        if not lines:
            return
        self._events.write("".join(lines))
        self._events.flush()
        self.n_events += len(lines)

    def save_checkpoint(self, state: dict, t: float | None = None) -> None:
        """Save the engine's state dict of arrays to checkpoint.npz atomically.

        Args:
            state: dict[str, array-like]; keys must not start with "__".
            t: the state's time [s]; default the last frame's time.
        """
        self._check_open()
        if t is None:
            if self._last_t is None:
                raise ValueError("save_checkpoint: no frame written yet; pass t")
            t = self._last_t
        arrays = {}
        for key, value in state.items():
            key = str(key)
            if key.startswith("__"):
                raise ValueError(f"save_checkpoint: key {key!r} is reserved")
            arr = np.asarray(value)
            if arr.dtype == object:
                raise ValueError(
                    f"save_checkpoint: state[{key!r}] is not a plain numeric/string array"
                )
            arrays[key] = arr
        arrays["__checkpoint_t__"] = np.float64(t)
        arrays["__checkpoint_frames__"] = np.int64(self.n_frames)
        arrays["__checkpoint_events__"] = np.int64(self.n_events)
        final = self.path / CHECKPOINT
        tmp = self.path / (CHECKPOINT + ".tmp")
        with open(tmp, "wb") as fh:
            np.savez(fh, **arrays)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, final)

    def update(self, **updates) -> None:
        """Merge `updates` into run.json (atomically), e.g. counters while running."""
        for key, value in updates.items():
            if key in ("format", "format_version"):
                continue
            self.meta[key] = value
        self.meta["n_frames"] = self.n_frames
        self.meta["n_events"] = self.n_events
        write_json_atomic(self.path / RUN_JSON, self.meta)

    def finish(self, status: str, message: str = "", **updates) -> None:
        """Record the final status ("finished", "interrupted", "failed"; "running" is refused),
        a one-line message and any metadata updates (steps, t_end, timings, counters …) in
        run.json, then close the files."""
        if status not in STATUSES or status == "running":
            raise ValueError(
                f"finish: status {status!r} is not one of finished, interrupted, failed"
            )
        if self._finished:
            raise ValueError(f"finish: {self.path} is already finished")
        self.meta["status"] = status
        self.meta["message"] = str(message)
        self.meta["ended"] = _now()
        self.update(**updates)
        self.close()
        self._finished = True

    def close(self) -> None:
        """Close the files without touching run.json's status (an interrupted writer)."""
        if getattr(self, "_h5", None) is not None:
            try:
                self._h5.flush()
                self._h5.close()
            finally:
                self._h5 = None
        if getattr(self, "_events", None) is not None:
            self._events.close()
            self._events = None

    def _check_open(self) -> None:
        if getattr(self, "_h5", None) is None:
            raise ValueError(f"RunWriter: {self.path} is closed")

    def __enter__(self) -> "RunWriter":
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        if self._finished or getattr(self, "_h5", None) is None:
            return
        if exc_type is None:
            self.finish("interrupted", "writer closed without finish()")
        elif issubclass(exc_type, KeyboardInterrupt):
            self.finish("interrupted", "interrupted by the user")
        else:
            self.finish("failed", f"{exc_type.__name__}: {exc}".splitlines()[0])


def _load_checkpoint(path: Path) -> tuple[dict, float | None]:
    import zipfile

    # np.load takes any file that is not a zip archive for a pickle, and says so ("allow_pickle")
    if not zipfile.is_zipfile(path):
        raise ReportError(f"{path}: unreadable checkpoint (not an .npz archive: cut off or "
                          f"overwritten)")
    try:
        with np.load(path, allow_pickle=False) as z:
            data = {k: z[k] for k in z.files}
    except Exception as exc:  # zipfile/ValueError/OSError: all mean the same to the user
        raise ReportError(f"{path}: unreadable checkpoint ({exc})") from None
    t = data.get("__checkpoint_t__")
    for key in _CKPT_PRIVATE:
        data.pop(key, None)
    return data, (float(t) if t is not None else None)


# --------------------------------------------------------------------------- reader


class RunDir:
    """Read a run directory (lazily: the trajectory is opened on first use).

    Attributes:
        path: Path; meta: the run.json dict; status, message: str; report: run.json's report block.
    Frames are read one at a time (`frame(i)`, `frames(...)`), so memory does not grow with
    the run's length.
    """

    def __init__(self, path):
        self.path = Path(path)
        if not self.path.is_dir():
            raise ReportError(f"{self.path}: no such run directory")
        self.meta = _read_json(self.path / RUN_JSON)
        self._h5 = None
        self._static: dict[str, np.ndarray] = {}

    # ------------------------------------------------------------------ metadata

    @property
    def status(self) -> str:
        return str(self.meta.get("status", "unknown"))

    @property
    def message(self) -> str:
        return str(self.meta.get("message", ""))

    @property
    def report(self) -> dict:
        rep = self.meta.get("report") or {}
        if not isinstance(rep, dict):
            raise ReportError(f"{self.path / RUN_JSON}: 'report' must be an object")
        return rep

    @property
    def name(self) -> str:
        return self.path.name

    # ------------------------------------------------------------------ trajectory

    @property
    def has_trajectory(self) -> bool:
        return (self.path / TRAJECTORY).exists()

    def _file(self):
        if self._h5 is None:
            import h5py

            p = self.path / TRAJECTORY
            if not p.exists():
                raise ReportError(f"{p}: missing (the run wrote no trajectory)")
            try:
                self._h5 = h5py.File(p, "r")
            except OSError as exc:
                if "lock" not in str(exc):
                    raise ReportError(f"{p}: unreadable HDF5 file ({exc})") from None
                # A running writer (another process) holds HDF5's file lock. Read without it:
                # every frame counted by `t` was flushed before `t` grew (see module docstring).
                try:
                    self._h5 = h5py.File(p, "r", locking=False)
                except OSError as exc2:
                    raise ReportError(f"{p}: unreadable HDF5 file ({exc2})") from None
            missing = [k for k in ("t",) + _FRAME_SETS + _STATIC_SETS if k not in self._h5]
            if missing:
                self._h5.close()
                self._h5 = None
                raise ReportError(f"{p}: missing dataset(s) {', '.join(missing)}")
        return self._h5

    def _get_static(self, name: str) -> np.ndarray:
        if name not in self._static:
            self._static[name] = self._file()[name][...]
        return self._static[name]

    def _names(self, attr: str) -> list[str]:
        raw = self._file().attrs.get(attr, "[]")
        if isinstance(raw, bytes):
            raw = raw.decode()
        try:
            return [str(s) for s in json.loads(raw)]
        except (json.JSONDecodeError, TypeError):
            raise ReportError(f"{self.path / TRAJECTORY}: attribute {attr} is not JSON") from None

    shape = property(lambda self: self._get_static("shape"), doc="(N, 4) [A m, B m, n1, n2]")
    kind = property(lambda self: self._get_static("kind"), doc="(N,) int64")
    wall_kind = property(lambda self: self._get_static("wall_kind"), doc="(W,) int64")
    wall_params = property(lambda self: self._get_static("wall_params"), doc="(W, 8) float64")
    wall_part = property(lambda self: self._get_static("wall_part"), doc="(W,) int64")
    part_center = property(lambda self: self._get_static("part_center"), doc="(P, 2) [m]")
    sensor_line = property(lambda self: self._get_static("sensor_line"), doc="(S, 4) [m]")
    kind_names = property(lambda self: self._names("kind_names"))
    part_names = property(lambda self: self._names("part_names"))
    sensor_names = property(lambda self: self._names("sensor_names"))

    @property
    def n_frames(self) -> int:
        """Number of complete frames (the length of `t`)."""
        return int(self._file()["t"].shape[0])

    @property
    def n_particles(self) -> int:
        return int(self.shape.shape[0])

    @property
    def n_parts(self) -> int:
        return int(self.part_center.shape[0])

    @property
    def times(self) -> np.ndarray:
        """(F,) float64 [s] frame times."""
        return self._file()["t"][...]

    def read(self, name: str, frames: slice | None = None) -> np.ndarray:
        """Read a frame dataset (`x`, `y`, `theta`, `vx`, `vy`, `omega`, `alive`, `part_angle`,
        `part_offset`, `t`) for a slice of frames (default all complete frames)."""
        if name not in ("t",) + _FRAME_SETS:
            raise ReportError(f"{self.path / TRAJECTORY}: no frame dataset {name!r}")
        f = self._file()
        sl = frames if frames is not None else slice(0, self.n_frames)
        start, stop, step = sl.indices(self.n_frames)
        data = f[name][start:stop:step] if stop > start else f[name][0:0]
        return data.astype(bool) if name == "alive" else data

    def frame(self, i: int) -> Frame:
        """Frame `i` (negative counts from the end) as a `Frame`."""
        f = self._file()
        nf = self.n_frames
        if i < 0:
            i += nf
        if not 0 <= i < nf:
            raise IndexError(f"{self.path / TRAJECTORY}: frame {i} out of range (0..{nf - 1})")
        x, y = f["x"][i], f["y"][i]
        vx, vy = f["vx"][i], f["vy"][i]
        return Frame(
            t=float(f["t"][i]),
            pos=np.stack([x, y], axis=1),
            theta=f["theta"][i],
            vel=np.stack([vx, vy], axis=1),
            omega=f["omega"][i],
            alive=f["alive"][i].astype(bool),
            part_angle=f["part_angle"][i],
            part_offset=f["part_offset"][i],
            index=i,
        )

    def frames(self, start: int = 0, stop: int | None = None, step: int = 1) -> Iterator[Frame]:
        """Iterate frames start, start + step, … < stop (default all), one read per frame."""
        if step < 1:
            raise ValueError(f"frames: step must be >= 1, got {step}")
        nf = self.n_frames
        stop = nf if stop is None else min(stop, nf)
        for i in range(start, stop, step):
            yield self.frame(i)

    # ------------------------------------------------------------------ events, checkpoint

    def events(self, as_dict: bool = False):
        """Sensor events in file order: a structured array of EVENT_DTYPE (fields time [s],
        particle, sensor, x [m], y [m], vx [m/s], vy [m/s], direction), or a dict of arrays."""
        ev = _parse_events(self.path / EVENTS)
        if as_dict:
            return {k: ev[k].copy() for k in EVENT_FIELDS}
        return ev

    def checkpoint(self) -> dict | None:
        """The last checkpoint's state dict (arrays), or None if there is none."""
        p = self.path / CHECKPOINT
        if not p.exists():
            return None
        return _load_checkpoint(p)[0]

    def checkpoint_time(self) -> float | None:
        """The last checkpoint's time [s], or None."""
        p = self.path / CHECKPOINT
        return _load_checkpoint(p)[1] if p.exists() else None

    def stats(self) -> dict | None:
        """stats.json if the reports wrote one, else None."""
        p = self.path / "stats.json"
        return _read_json(p) if p.exists() else None

    def close(self) -> None:
        if self._h5 is not None:
            self._h5.close()
            self._h5 = None

    def __enter__(self) -> "RunDir":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def __del__(self):
        try:
            self.close()
        except Exception:
            pass

    def __repr__(self) -> str:
        return f"RunDir({str(self.path)!r}, status={self.status!r})"


def open_run(path) -> RunDir:
    """Open a run directory for reading (a RunDir passes through).

    Raises:
        ReportError: the directory or its run.json is missing or corrupt.
    """
    if isinstance(path, RunDir):
        return path
    return RunDir(path)
