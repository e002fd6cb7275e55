"""Seeding-uniformity statistics from sensor events (ISO 7256-1, Kachman & Smith, GB/T 6973).

Inputs: the crossing times of one sensor (the one named in run.json's `[report] sensor`, default
the first sensor, index 0) in ONE direction. The engine reports `direction` = the side of the
sensor segment a -> b the seed crossed to (+1 left of a -> b, −1 right), so which sign means
"downward" depends on how the line was drawn. The default `direction="down"` resolves it from the
sensor's geometry: the side whose normal points down (−y) — +1 for a line drawn right-to-left,
−1 for one drawn left-to-right. For a (near-)vertical sensor, or without the sensor geometry,
"down" falls back to the direction most crossings took (noted in `notes`). `direction` may also
be +1 / −1 (that sign only), "majority", or 0 / "both". A seed is counted once, at its first
crossing in that direction: one that bounces back up across a non-removing sensor and falls
through again is not a second seed (`sensor.repeat_crossings` counts such crossings).
Settings: forward speed v [km/h], and the nominal release rate r [seeds/s] — a seed wheel's n/60 · z (speed n [rpm], z cells per
revolution), or `[report] release_rate` given for any meter (a belt's speed over its hole pitch, a
slide's stroke rate), which then takes precedence.

Definitions (shared/research/seed-meter-domain.md §1):
    spacing        x_k = v (t_{k+1} − t_k) over the sorted times, v in m/s; N' = number of x_k
    Xr             theoretical spacing v / r [m], r = n/60 · z; the cell period is T = 1 / r
    classes        relative to Xr (never the mean): multiple x ≤ 0.5 Xr; single (qualified)
                   0.5 Xr < x ≤ 1.5 Xr; miss x > 1.5 Xr. Divisions I–V of ISO 7256-1 (0.5, 1.5,
                   2.5, 3.5 Xr). A ratio x/Xr within BOUNDARY_TOL of a boundary counts as on it
                   (event times are floats; 0.5 Xr built from float times must stay a multiple).
    multiples_index D = n(multiple)/N' · 100;  miss_index M = n(miss)/N' · 100;
    quality_of_feed_index A = n(single)/N' · 100 = 100 − D − M
    precision      Kachman & Smith (1995): C = s2 / Xr · 100, s2 the sample standard deviation
                   (n − 1) of the single spacings. `precision_cv_mean` = s2 / mean(single) · 100
                   (Bracy & Parish's "CV of the spacings after omitting misses and multiples").
                   The brief marks the K&S normalisation by Xr as [U]; both are reported.
    gbt6973        合格指数 A, 重播指数 D, 漏播指数 M (same classes and denominator N'), and
                   合格粒距变异系数 C = σ/x̄ · 100 of the qualified spacings (σ with n − 1).
    cells          seeds per cell at release: each arrival is assigned to a window of one cell
                   period T, windows [φ + kT, φ + (k+1)T). The phase φ is chosen among
                   PHASE_CANDIDATES equally spaced phases (plus the one half a period from the
                   circular mean arrival phase) to minimise the number of arrivals within
                   EDGE_FRACTION·T of a window edge, ties broken by the largest distance of the
                   nearest arrival to an edge. Windows from the first to the last arrival's
                   window are counted; shares of windows with 0, 1, 2 and ≥ 3 seeds.
    flow           seeds per second in consecutive whole windows of `flow_window` [s] (default
                   10 cell periods) from the first arrival, and their CV (n − 1) [%] — the drill
                   metric (排种量稳定性).
Fewer than 3 arrivals: `status` says so; indices that cannot be computed are None (null in
stats.json), never NaN or a division by zero.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from reports import ReportError
from reports.standards import DEFAULT_STANDARD, evaluate, thresholds_for

__all__ = [
    "compute_stats",
    "write_stats",
    "classify_spacings",
    "seeds_per_cell",
    "seed_flow",
    "report_settings",
    "BOUNDARY_TOL",
    "FEW_FLOW_WINDOWS",
    "EDGE_FRACTION",
    "PHASE_CANDIDATES",
    "FEW_SPACINGS",
    "STALL_PERIODS",
    "record_end",
]

BOUNDARY_TOL = 1e-9  # relative tolerance on x / Xr at the 0.5 and 1.5 boundaries
FEW_FLOW_WINDOWS = 5  # a flow CV from fewer windows than this is noted as rough
STALL_PERIODS = 5.0  # no seed in this many cell periods before the record's end: stopped delivering
EDGE_FRACTION = 0.1  # an arrival within this fraction of T of a window edge is "near" it
PHASE_CANDIDATES = 200
FLOW_WINDOW_CELLS = 10  # default flow window [cell periods]
FEW_SPACINGS = 20  # below this many spacings the notes say how much one seed moves an index
STATS_JSON = "stats.json"


def _f(x) -> float | None:
    """float or None (JSON-safe)."""
    if x is None:
        return None
    x = float(x)
    return x if math.isfinite(x) else None


def _positive(x) -> bool:
    """x is a finite number > 0 (not a bool)."""
    return (isinstance(x, (int, float, np.integer, np.floating)) and not isinstance(x, bool)
            and math.isfinite(float(x)) and float(x) > 0.0)


def _cv(values: np.ndarray, about: float | None = None) -> float | None:
    """Sample standard deviation (n − 1) divided by `about` (default the mean), in %."""
    if values.size < 2:
        return None
    ref = float(np.mean(values)) if about is None else float(about)
    if ref <= 0.0:
        return None
    return _f(np.std(values, ddof=1) / ref * 100.0)


def classify_spacings(ratio: np.ndarray) -> np.ndarray:
    """Class of each spacing from r = x / Xr: 0 multiple (r ≤ 0.5), 1 single (0.5 < r ≤ 1.5),
    2 miss (r > 1.5), with BOUNDARY_TOL on the boundaries.

    Args:
        ratio: (K,) float64 spacings in units of Xr.
    Returns:
        (K,) int64 class.
    """
    r = np.asarray(ratio, dtype=np.float64)
    cls = np.ones(r.shape, dtype=np.int64)
    cls[r <= 0.5 * (1.0 + BOUNDARY_TOL)] = 0
    cls[r > 1.5 * (1.0 + BOUNDARY_TOL)] = 2
    return cls


def _divisions(ratio: np.ndarray) -> dict:
    edges = np.array([0.5, 1.5, 2.5, 3.5]) * (1.0 + BOUNDARY_TOL)
    idx = np.searchsorted(edges, ratio, side="left")  # r == edge → lower division
    counts = np.bincount(idx, minlength=5)
    return {name: int(c) for name, c in zip(("I", "II", "III", "IV", "V"), counts)}


def seeds_per_cell(times: np.ndarray, period: float, t_end: float | None = None) -> dict:
    """Seeds per cell window (see the module docstring for the phase rule).

    Args:
        times: (K,) float64 arrival times [s].
        period: cell period T [s] > 0.
        t_end: the end of the record [s] (the run's); the whole windows between the last arrival
            and it are counted, empty (cells that passed with no seed); None: up to the last one.
    Returns:
        dict: period_s, phase_s (window edges at phase_s + k·T), n_windows, first_window_start_s,
        counts {"0", "1", "2", "3+"} (number of windows), shares (fractions, None when no
        windows), percent, per_window (list of seed counts, in window order).
    """
    t = np.sort(np.asarray(times, dtype=np.float64))
    out = {
        "period_s": _f(period),
        "phase_s": None,
        "n_windows": 0,
        "first_window_start_s": None,
        "counts": {"0": 0, "1": 0, "2": 0, "3+": 0},
        "shares": {"0": None, "1": None, "2": None, "3+": None},
        "percent": {"0": None, "1": None, "2": None, "3+": None},
        "per_window": [],
    }
    if t.size == 0 or not period > 0.0:
        return out
    u = np.mod(t, period) / period  # arrival phases in [0, 1)
    z = np.mean(np.exp(2j * np.pi * u))
    mean_phase = (np.angle(z) / (2.0 * np.pi)) % 1.0
    candidates = np.concatenate(
        [[(mean_phase + 0.5) % 1.0], np.arange(PHASE_CANDIDATES) / PHASE_CANDIDATES]
    )
    best = None
    for c in candidates:
        d = np.abs(((u - c) + 0.5) % 1.0 - 0.5)  # circular distance of each arrival to an edge
        key = (int(np.count_nonzero(d < EDGE_FRACTION)), -float(d.min()))
        if best is None or key < best[0]:
            best = (key, c)
    phase = best[1] * period
    k = np.floor((t - phase) / period).astype(np.int64)
    per_window = np.bincount(k - k.min())
    if t_end is not None and t_end > t[-1]:
        whole = int(np.floor((t_end - phase) / period * (1.0 + 1e-12))) - k.min()  # ends <= t_end
        if whole > per_window.size:
            per_window = np.concatenate([per_window, np.zeros(whole - per_window.size, np.int64)])
    n_win = int(per_window.size)
    counts = {
        "0": int(np.count_nonzero(per_window == 0)),
        "1": int(np.count_nonzero(per_window == 1)),
        "2": int(np.count_nonzero(per_window == 2)),
        "3+": int(np.count_nonzero(per_window >= 3)),
    }
    out.update(
        phase_s=_f(phase),
        n_windows=n_win,
        first_window_start_s=_f(phase + k.min() * period),
        counts=counts,
        shares={key: c / n_win for key, c in counts.items()},
        percent={key: 100.0 * c / n_win for key, c in counts.items()},
        per_window=[int(c) for c in per_window],
    )
    return out


def seed_flow(times: np.ndarray, window: float, t_end: float | None = None) -> dict:
    """Seed flow in consecutive whole windows from the first arrival.

    Args:
        times: (K,) float64 arrival times [s]; window: window length [s] > 0.
        t_end: the end of the record [s]: whole windows up to it (a meter that stopped delivering
            has windows of no seeds); None: up to the last arrival.
    Returns:
        dict: window_s, t_start_s, n_windows, t (window starts [s]), rate (seeds/s per window),
        mean_rate (seeds/s, None without a whole window), cv (% , None with fewer than 2).
    """
    t = np.sort(np.asarray(times, dtype=np.float64))
    out = {
        "window_s": _f(window),
        "t_start_s": None,
        "n_windows": 0,
        "t": [],
        "rate": [],
        "mean_rate": None,
        "cv": None,
    }
    if t.size == 0 or not window > 0.0:
        return out
    last = max(t[-1], t_end) if t_end is not None else t[-1]
    n_win = int(math.floor((last - t[0]) / window * (1.0 + 1e-12)))
    if n_win < 1:
        out["t_start_s"] = _f(t[0])
        return out
    edges = t[0] + window * np.arange(n_win + 1)
    # half-open windows [start, start + window); an arrival within 1e-9 window of an edge
    # belongs to the later window (float times built as k·dt land a hair either side)
    k = np.floor((t - t[0]) / window + 1e-9).astype(np.int64)
    counts = np.bincount(k[k < n_win], minlength=n_win)
    rate = counts / window
    out.update(
        t_start_s=_f(t[0]),
        n_windows=n_win,
        t=[float(x) for x in edges[:-1]],
        rate=[float(r) for r in rate],
        mean_rate=_f(rate.mean()),
        cv=_cv(rate.astype(np.float64)),
    )
    return out


def _resolve_direction(direction, line, dirn: np.ndarray) -> tuple[int, str]:
    """The event `direction` value to count (+1, −1, or 0 for both) and how it was chosen."""
    if isinstance(direction, str):
        key = direction.strip().lower()
        if key in ("both", "all"):
            return 0, "both directions"
        if key not in ("down", "downward", "majority"):
            raise ReportError(
                f"report.direction: expected 'down', 'majority', 'both', +1 or -1, got "
                f"{direction!r}"
            )
        if key != "majority" and line is not None:
            x0, y0, x1, y1 = (float(v) for v in line)
            ex = x1 - x0
            length = math.hypot(ex, y1 - y0)
            # left normal of a -> b is (−ey, ex): it points down when ex < 0
            if length > 0 and abs(ex) > 1e-6 * length:
                return (1 if ex < 0 else -1), "downward (from the sensor line's orientation)"
        n_pos = int(np.count_nonzero(dirn > 0))
        n_neg = int(np.count_nonzero(dirn < 0))
        how = "majority" if key == "majority" else "majority (the sensor line is vertical or " \
            "its geometry unknown)"
        return (1 if n_pos >= n_neg else -1), how
    if isinstance(direction, bool) or not isinstance(direction, (int, np.integer, float)):
        raise ReportError(f"report.direction: expected 'down', +1, -1 or 0, got {direction!r}")
    d = int(np.sign(direction))
    return d, ("both directions" if d == 0 else f"direction {d:+d} as requested")


def _select(events, sensor, sensor_names, direction, sensor_lines):
    if isinstance(events, dict):
        cols = events
    else:
        ev = np.asarray(events)
        if ev.dtype.names is None:
            raise ReportError("events: expected a structured array or dict with time, sensor, "
                              "direction fields")
        cols = {k: ev[k] for k in ev.dtype.names}
    for key in ("time", "sensor", "direction"):
        if key not in cols:
            raise ReportError(f"events: missing field {key!r}")
    time = np.asarray(cols["time"], dtype=np.float64)
    sens = np.asarray(cols["sensor"], dtype=np.int64)
    dirn = np.asarray(cols["direction"], dtype=np.int64)
    names = list(sensor_names or [])
    if sensor is None:
        index = 0
    elif isinstance(sensor, (int, np.integer)):
        index = int(sensor)
    else:
        if str(sensor) not in names:
            known = ", ".join(names) if names else "none recorded"
            raise ReportError(f"report.sensor: unknown sensor {sensor!r} (known: {known})")
        index = names.index(str(sensor))
    if names and not 0 <= index < len(names):
        raise ReportError(f"report.sensor: index {index} out of range ({len(names)} sensors)")
    info = {"index": index, "name": names[index] if index < len(names) else None}
    at = sens == index
    line = None
    if sensor_lines is not None:
        lines = np.asarray(sensor_lines, dtype=np.float64).reshape(-1, 4)
        if index < lines.shape[0]:
            line = lines[index]
    value, how = _resolve_direction(direction, line, dirn[at])
    sel = at if value == 0 else at & (dirn == value)
    other = int(np.count_nonzero(at & ~sel))
    info["direction"] = value
    info["direction_rule"] = how
    # a seed is counted once, at its first crossing: one that bounced back up and fell through
    # again crossed down twice, and its second crossing was a false multiple
    info["repeat_crossings"] = 0
    if "particle" in cols and np.any(sel):
        idx = np.flatnonzero(sel)
        idx = idx[np.argsort(time[idx], kind="stable")]
        _, first = np.unique(np.asarray(cols["particle"], dtype=np.int64)[idx], return_index=True)
        info["repeat_crossings"] = int(idx.size - first.size)
        sel = np.zeros_like(sel)
        sel[idx[first]] = True
    return np.sort(time[sel]), info, other, int(time.size)


def compute_stats(
    events,
    *,
    forward_speed_kmh: float,
    cells: int | None = None,
    wheel_rpm: float | None = None,
    release_rate: float | None = None,
    sensor: int | str | None = None,
    sensor_names=None,
    sensor_lines=None,
    direction: int | str = "down",
    standard: str = DEFAULT_STANDARD,
    flow_window: float | None = None,
    t_end: float | None = None,
) -> dict:
    """Seeding-uniformity statistics (definitions in the module docstring).

    Args:
        events: structured array (fields time [s], sensor, direction, …; see
            `reports.run_io.EVENT_DTYPE`) or dict of (K,) arrays.
        forward_speed_kmh: forward (belt) speed v [km/h] > 0.
        cells: cells per wheel revolution z ≥ 1 (needed without `release_rate`).
        wheel_rpm: wheel speed n [rev/min] > 0 (needed without `release_rate`).
        release_rate: nominal release rate r [seeds/s] > 0; default n/60 · z. Given, it sets the
            cell period and Xr, and `cells` / `wheel_rpm` are only recorded.
        sensor: sensor index or name (names need `sensor_names`); default the first (0).
        sensor_names: names of the sensors by index.
        sensor_lines: (S, 4) float64 [m] sensor segments [x0, y0, x1, y1] (to resolve "down").
        direction: "down" (default), "majority", +1 / −1 (that sign only), 0 or "both" — see
            the module docstring.
        standard: threshold table name (`reports.standards.STANDARDS`).
        flow_window: flow window [s]; default 10 cell periods.
        t_end: the end of the record [s] (the run's simulated time): the cells and flow windows
            run to it, and a last arrival `STALL_PERIODS` (5) cell periods or more before it is
            named (`tail_gap_s`: the meter stopped delivering; a miss or two at the end is not
            that). None: the record ends at the last seed.

    Returns:
        a JSON-ready dict: status, settings, sensor, xr_m, cell_period_s, n_events, spacings
        (list [m]), multiples_index, miss_index, quality_of_feed_index, precision,
        precision_cv_mean (percent), divisions, gbt6973, cells, flow, thresholds, checks, notes.

    Raises:
        ReportError: non-positive speed, cells, rpm or rate; unknown sensor or standard.
    """
    checked = [("forward_speed_kmh", forward_speed_kmh)]
    if release_rate is None:
        checked += [("cells", cells), ("wheel_rpm", wheel_rpm)]
    else:  # the wheel's figures, if any, are only recorded
        checked += [("release_rate", release_rate)]
        cells = cells if _positive(cells) and float(cells) == int(cells) else None
        wheel_rpm = wheel_rpm if _positive(wheel_rpm) else None
    for key, value in checked:
        if not _positive(value):
            raise ReportError(f"report.{key}: expected a positive number, got {value!r}")
    if cells is not None:
        if float(cells) != int(cells):
            raise ReportError(f"report.cells: expected a whole number of cells, got {cells!r}")
        cells = int(cells)
    v = float(forward_speed_kmh) / 3.6  # [m/s]
    rate = float(release_rate) if release_rate is not None else float(wheel_rpm) / 60.0 * cells
    period = 1.0 / rate  # cell period T [s]
    xr = v * period  # theoretical spacing [m]

    times, sensor_info, n_other, n_total = _select(events, sensor, sensor_names, direction,
                                                   sensor_lines)
    n = int(times.size)
    spacings = v * np.diff(times) if n >= 2 else np.zeros(0)
    ratio = spacings / xr
    notes: list[str] = []
    if sensor_info.get("repeat_crossings"):
        k = sensor_info["repeat_crossings"]
        notes.append(f"{k} crossing{'s' if k > 1 else ''} by seeds already counted (bounced back "
                     f"across the sensor and through it again) not counted again")

    stats: dict = {
        "status": "ok",
        "settings": {
            "forward_speed_kmh": float(forward_speed_kmh),
            "forward_speed_m_s": v,
            "cells": cells,
            "wheel_rpm": None if wheel_rpm is None else float(wheel_rpm),
            "release_rate_per_s": rate,
            "release_rate_rule": ("report.release_rate" if release_rate is not None
                                  else "wheel: rpm/60 × cells"),
            "direction": sensor_info["direction"],
            "direction_rule": sensor_info["direction_rule"],
            "standard": standard,
        },
        "sensor": sensor_info,
        "xr_m": xr,
        "cell_period_s": period,
        "n_events": n,
        "n_events_all_sensors": n_total,
        "n_events_other_direction": n_other,
        "event_times": [float(x) for x in times],
        "n_spacings": int(spacings.size),
        "spacings": [float(x) for x in spacings],
        "mean_spacing_m": _f(spacings.mean()) if spacings.size else None,
        "cv_spacing": _cv(spacings),
        "multiples_index": None,
        "miss_index": None,
        "quality_of_feed_index": None,
        "precision": None,
        "precision_cv_mean": None,
        "precision_definition": "Kachman & Smith (1995): s2 / Xr of the single spacings [%]",
        "divisions": _divisions(ratio),
    }
    if n < 3:
        stats["status"] = (
            f"too few seeds crossed the sensor ({n}) to compute spacings"
            if n < 2
            else f"too few seeds crossed the sensor ({n}): 1 spacing, statistics not meaningful"
        )
        if n < 2:  # (two seeds get the "only 1 spacing" note below)
            notes.append("run longer: a seed needs the time from the fill to the sensor (about half "
                         "a turn of the wheel) before it is counted, and the indices need 20 or "
                         "more spacings")
    if sensor_info["direction_rule"].startswith("majority ("):
        notes.append(f"counting direction {sensor_info['direction']:+d}: "
                     + sensor_info["direction_rule"])
    if n_other and n_other > n:
        notes.append(
            f"{n_other} crossings of this sensor are in the other direction and were not "
            f"counted ({sensor_info['direction_rule']}); is the sensor line drawn the other "
            "way round, or do seeds move upward through it?"
        )

    gbt = {
        "qualified_index": None,
        "multiple_index": None,
        "miss_index": None,
        "cv_qualified": None,
        "n_qualified": 0,
        "n_multiple": 0,
        "n_miss": 0,
        "labels": {
            "qualified_index": "合格指数",
            "multiple_index": "重播指数",
            "miss_index": "漏播指数",
            "cv_qualified": "合格粒距变异系数",
        },
    }
    if spacings.size:
        cls = classify_spacings(ratio)
        k = spacings.size
        n_mult = int(np.count_nonzero(cls == 0))
        n_single = int(np.count_nonzero(cls == 1))
        n_miss = int(np.count_nonzero(cls == 2))
        singles = spacings[cls == 1]
        stats.update(
            multiples_index=100.0 * n_mult / k,
            miss_index=100.0 * n_miss / k,
            quality_of_feed_index=100.0 * n_single / k,
            precision=_cv(singles, about=xr),
            precision_cv_mean=_cv(singles),
            n_multiple=n_mult,
            n_single=n_single,
            n_miss=n_miss,
        )
        gbt.update(
            qualified_index=100.0 * n_single / k,
            multiple_index=100.0 * n_mult / k,
            miss_index=100.0 * n_miss / k,
            cv_qualified=_cv(singles),
            n_qualified=n_single,
            n_multiple=n_mult,
            n_miss=n_miss,
        )
        if k < FEW_SPACINGS:
            notes.append(f"only {k} spacing{'' if k == 1 else 's'}: one seed more or less moves "
                         f"each index by about {100.0 / k:.0f} points; run longer (or replicates) "
                         f"before judging a design")
        if singles.size < 2:
            notes.append(
                f"precision needs at least 2 single spacings ({singles.size} found): not computed"
            )
    stats["gbt6973"] = gbt
    end = float(t_end) if t_end is not None and n and float(t_end) > times[-1] else None
    stats["tail_gap_s"] = None
    if end is not None and end - times[-1] >= STALL_PERIODS * period:
        gap = end - times[-1]
        stats["tail_gap_s"] = gap
        notes.append(f"no seed crossed the sensor in the last {gap:.3g} s of the run "
                     f"({gap / period:.1f} cell periods, after t = {times[-1]:.4g} s): the meter "
                     f"stopped delivering (a bridged or empty hopper?); the spacing indices end at "
                     f"the last seed, the cells and flow tables count the empty time")
    stats["cells"] = seeds_per_cell(times, period, end)
    window = float(flow_window) if flow_window else FLOW_WINDOW_CELLS * period
    stats["flow"] = seed_flow(times, window, end)
    if stats["flow"]["cv"] is None and n >= 2:
        notes.append(
            f"flow CV needs at least 2 whole windows of {window:.4g} s "
            f"({stats['flow']['n_windows']} in the record)"
        )
    elif stats["flow"]["cv"] is not None and stats["flow"]["n_windows"] < FEW_FLOW_WINDOWS:
        notes.append(f"flow CV from only {stats['flow']['n_windows']} windows of {window:.4g} s: "
                     f"run longer before judging the flow's steadiness")
    c = stats["cells"]["counts"]
    if stats.get("multiples_index") and not (c["2"] or c["3+"]):
        notes.append("the spacing multiples are two seeds closer than 0.5 Xr in neighbouring cell "
                     "windows (one late, the next early): no window holds two, so the seeds-per-"
                     "cell table shows no doubles")
    thr = thresholds_for(standard, xr)
    stats["thresholds"] = thr
    stats["checks"] = evaluate(stats, thr)
    stats["notes"] = notes
    return stats


def report_settings(run) -> dict:
    """The `[report]` settings of a run (run.json's `report` block), validated.

    Returns:
        dict forward_speed_kmh, cells, wheel_rpm, release_rate (None: the wheel's), sensor (or
        None), standard, direction, flow_window (or None). With a release rate, cells and
        wheel_rpm may be None.
    Raises:
        ReportError naming run.json and the key.
    """
    from reports.run_io import RUN_JSON

    rep = run.report
    where = run.path / RUN_JSON
    out = {}
    rate = rep.get("release_rate")
    if rate is None and "wheel_rpm" in rep and rep["wheel_rpm"] is None:  # no seed wheel
        raise ReportError(f"{where}: the scene has no seed wheel (no rotating part, report.wheel): "
                          f"the spacing statistics are judged by its speed and cells per revolution, "
                          f"or by report.release_rate [seeds/s] given in the scene")
    keys = [("forward_speed_kmh", "km/h")]
    if rate is None:
        keys += [("cells", "cells per revolution"), ("wheel_rpm", "rev/min")]
    else:
        keys += [("release_rate", "seeds/s")]
        out["cells"] = rep.get("cells")
        out["wheel_rpm"] = rep.get("wheel_rpm")
    out["release_rate"] = None
    for key, unit in keys:
        value = rep.get(key)
        if value is None:
            raise ReportError(f"{where}: report.{key} missing (expected a number [{unit}])")
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
            raise ReportError(f"{where}: report.{key} = {value!r}, expected a positive number "
                              f"[{unit}]")
        out[key] = value
    out["sensor"] = rep.get("sensor")
    out["standard"] = rep.get("standard") or DEFAULT_STANDARD
    direction = rep.get("direction")
    out["direction"] = "down" if direction is None else direction
    out["flow_window"] = rep.get("flow_window")
    return out


def record_end(meta: dict) -> float | None:
    """The simulated time [s] a run's events cover (run.json ``t_end``), None if not recorded."""
    try:
        t = float(meta.get("t_end"))
    except (TypeError, ValueError):
        return None
    return t if math.isfinite(t) and t > 0.0 else None


def write_stats(run_dir, *, standard: str | None = None, sensor=None) -> dict:
    """Compute the statistics of a run directory from its events and run.json's report block
    and write them to `stats.json` (atomically).

    Args:
        run_dir: path or `RunDir`.
        standard: override report.standard; sensor: override report.sensor (index or name).
    Returns:
        the statistics dict (see `compute_stats`), with a `run` block (path, status).
    """
    from reports.run_io import jam_counts, jam_summary, open_run, write_json_atomic

    run = open_run(run_dir)
    cfg = report_settings(run)
    names = run.sensor_names if run.has_trajectory else run.meta.get("sensor_names", [])
    stats = compute_stats(
        run.events(),
        forward_speed_kmh=cfg["forward_speed_kmh"],
        cells=cfg["cells"],
        wheel_rpm=cfg["wheel_rpm"],
        release_rate=cfg["release_rate"],
        sensor=sensor if sensor is not None else cfg["sensor"],
        sensor_names=names,
        sensor_lines=run.sensor_line if run.has_trajectory else None,
        direction=cfg["direction"],
        standard=standard or cfg["standard"],
        flow_window=cfg["flow_window"],
        t_end=record_end(run.meta),
    )
    stats["run"] = {"path": str(Path(run.path)), "status": run.status, "message": run.message}
    jams = run.meta.get("jams") or []
    born = (run.meta.get("counters") or {}).get("born")
    stats["jammed"] = {"count": len(jams),
                       "percent_of_fed": (100.0 * len(jams) / born) if born else None,
                       "by_kind": jam_counts(jams)}
    if jams:
        stats.setdefault("notes", []).append(
            f"{len(jams)} seed(s) jammed and were taken out ({jam_summary(jams)}; on_jam = "
            f"\"remove\"; a real meter crushes or cuts them): see the jammed seeds in the report.")
    write_json_atomic(Path(run.path) / STATS_JSON, stats)
    return stats
