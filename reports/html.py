"""The run report: one self-contained `report.html` a designer can open or send.

`write_report(run_dir)` computes stats.json, the plots and the animations, then writes a page with
every image base64-embedded (`data:` URIs), the animation as a base64 `<video>` (MP4) and/or
`<img>` (GIF), inline CSS, and no external reference or script — it opens offline.

Sections (element ids): status, summary (scene), animation, statistics (indices with the
standard's limits and pass/fail), cells (seeds per cell), plots, counters (steps, dt, wall time,
contact fallbacks/failures, seeds removed/left). An interrupted or failed run says so at the top;
whatever could not be produced (too few seeds, no frames) is stated in its section.
"""

from __future__ import annotations

import base64
import html as _html
import json
from pathlib import Path

import numpy as np

from reports import ReportError
from reports.animate import DEFAULT_FPS, DEFAULT_SIZE, write_animations
from reports.plots import PLOT_FILES, write_plots
from reports.run_io import jam_summary, open_run
from reports.stats import STATS_JSON, write_stats

__all__ = ["write_report", "page", "data_uri", "stats_table", "CSS", "REPORT_HTML"]

REPORT_HTML = "report.html"

CSS = """
body { font-family: system-ui, -apple-system, 'Segoe UI', Roboto, 'Noto Sans CJK SC', sans-serif;
       margin: 0 auto; max-width: 1100px; padding: 1em 2em; color: #222; }
h1 { font-size: 1.6em; margin-bottom: 0.2em; }
h2 { border-bottom: 1px solid #ccc; padding-bottom: 0.2em; margin-top: 1.6em; }
table { border-collapse: collapse; margin: 0.5em 0; }
th, td { border: 1px solid #ccc; padding: 0.25em 0.6em; text-align: left; vertical-align: top; }
th { background: #f2f2f2; }
td.num { text-align: right; font-variant-numeric: tabular-nums; }
.pass { color: #1a7f37; font-weight: 600; }
.fail { color: #c62828; font-weight: 600; }
.na { color: #777; }
.banner { padding: 0.6em 1em; border-radius: 4px; margin: 0.6em 0; }
.banner.finished { background: #e8f5e9; border: 1px solid #a5d6a7; }
.banner.running, .banner.interrupted { background: #fff8e1; border: 1px solid #ffcc80; }
.banner.failed { background: #ffebee; border: 1px solid #ef9a9a; }
.note { color: #555; font-size: 0.92em; }
img.plot { max-width: 100%; margin: 0.3em 0; border: 1px solid #eee; }
video, img.anim { max-width: 100%; border: 1px solid #ddd; }
.grid { display: flex; flex-wrap: wrap; gap: 1em; }
pre { background: #f7f7f7; padding: 0.6em; overflow-x: auto; font-size: 0.85em; }
"""

_MIME = {".png": "image/png", ".gif": "image/gif", ".mp4": "video/mp4"}


def data_uri(path) -> str:
    """`data:` URI of a PNG, GIF or MP4 file (base64)."""
    path = Path(path)
    mime = _MIME.get(path.suffix.lower())
    if mime is None:
        raise ReportError(f"{path}: cannot embed files of type {path.suffix!r}")
    return f"data:{mime};base64," + base64.b64encode(path.read_bytes()).decode("ascii")


def esc(value) -> str:
    """HTML-escaped text. "http" is written as "&#104;ttp" (renders the same): user text such as
    a material citation must not put a web address into the raw page, which has none."""
    return _html.escape(str(value), quote=True).replace("http", "&#104;ttp")


def fmt(value, digits: int = 2, unit: str = "") -> str:
    """A number for a table cell ('—' for None)."""
    if value is None:
        return "—"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, (int, np.integer)):
        return f"{int(value)}{unit}"
    if isinstance(value, (float, np.floating)):
        return f"{float(value):.{digits}f}{unit}"
    return esc(value)


def _pass_cell(ok) -> str:
    if ok is None:
        return '<td class="na">n/a</td>'
    return '<td class="pass">pass</td>' if ok else '<td class="fail">fail</td>'


def page(title: str, body: str) -> str:
    """A complete self-contained HTML document (inline CSS, no scripts, no external links)."""
    return (
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n"
        f"<title>{esc(title)}</title>\n<style>{CSS}</style>\n</head>\n<body>\n{body}\n"
        "</body>\n</html>\n"
    )


def fmt_against(value, limit, digits: int = 2) -> str:
    """`value` with `digits` decimals, or as many more (up to 6) as it takes not to print the
    limit it was judged against: 30.004 % failing "≤ 30 %" read "30.00 | ≤ 30 % | fail"."""
    if not isinstance(value, (float, np.floating)) or limit is None or value == limit:
        return fmt(value, digits)
    d = digits
    while d < 6 and float(f"{float(value):.{d}f}") == float(limit):
        d += 1
    return f"{float(value):.{d}f}"


def stats_table(stats: dict) -> str:
    """The indices table with the standard's limits and pass/fail (HTML fragment)."""
    checks = {c["index"]: c for c in stats.get("checks", [])}
    gbt = stats.get("gbt6973", {})
    rows = [
        ("quality_of_feed_index", "Quality of feed index A (合格指数)",
         stats.get("quality_of_feed_index")),
        ("multiples_index", "Multiples index D (重播指数)", stats.get("multiples_index")),
        ("miss_index", "Miss index M (漏播指数)", stats.get("miss_index")),
        ("precision", "Precision C = s₂/Xr (Kachman & Smith)", stats.get("precision")),
        ("precision_cv_mean", "CV of singles about their mean", stats.get("precision_cv_mean")),
        ("gbt6973.cv_qualified", "合格粒距变异系数 (GB/T 6973)", gbt.get("cv_qualified")),
        ("flow.cv", "Seed-flow CV (drills, 排种量稳定性)", (stats.get("flow") or {}).get("cv")),
    ]
    out = ['<table><tr><th>index</th><th>value [%]</th><th>limit</th><th>result</th></tr>']
    for key, label, value in rows:
        chk = checks.get(key)
        limit = f"{esc(chk['op'])} {chk['limit']:g} %" if chk else ""
        result = _pass_cell(chk["pass"]) if chk else "<td></td>"
        shown = fmt_against(value, chk["limit"]) if chk else fmt(value)
        out.append(f'<tr><td>{esc(label)}</td><td class="num">{shown}</td>'
                   f"<td>{limit}</td>{result}</tr>")
    out.append("</table>")
    return "\n".join(out)


def _section(sid: str, title: str, content: str) -> str:
    return f'<section id="{sid}">\n<h2>{esc(title)}</h2>\n{content}\n</section>'


def _kv_table(items) -> str:
    rows = "".join(f"<tr><th>{esc(k)}</th><td>{v}</td></tr>" for k, v in items)
    return f"<table>{rows}</table>"


def _summary(run, stats) -> str:
    meta = run.meta
    scene = meta.get("scene") or {}
    items = []
    if isinstance(scene, dict):
        for key in ("name", "file", "path", "drawing"):
            if key in scene:
                val = scene[key]
                if isinstance(val, dict):
                    val = val.get("file", json.dumps(val, ensure_ascii=False))
                items.append((key, esc(val)))
    if run.has_trajectory:
        try:
            items += [
                ("seeds (N)", fmt(run.n_particles)),
                ("seed kinds", esc(", ".join(run.kind_names) or "—")),
                ("parts", esc(", ".join(run.part_names) or "—")),
                ("walls (W)", fmt(int(run.wall_kind.shape[0]))),
                ("sensors", esc(", ".join(run.sensor_names) or "—")),
                ("frames", fmt(run.n_frames)),
            ]
        except ReportError as exc:
            items.append(("trajectory", esc(exc)))
    else:
        items.append(("trajectory", "missing"))
    rep = meta.get("report") or {}
    for key, unit in (("forward_speed_kmh", " km/h"), ("cells", ""), ("wheel_rpm", " rpm"),
                      ("release_rate", " seeds/s")):
        if rep.get(key) is not None:
            items.append((key, esc(f"{rep[key]}{unit}")))
    if stats and stats.get("xr_m") is not None:
        items.append(("theoretical spacing Xr", fmt(stats["xr_m"] * 100, 2, " cm")))
    items.append(("run directory", esc(run.path)))
    body = _kv_table(items)
    if scene:
        body += ("<details><summary>resolved scene</summary><pre>"
                 + esc(json.dumps(scene, indent=2, ensure_ascii=False)) + "</pre></details>")
    return body


def _counters(run) -> str:
    meta = run.meta
    items = [("status", esc(run.status))]
    for key in ("steps", "dt", "t_end", "seed"):
        if key in meta:
            value = meta[key]
            items.append((key, esc(f"{value:.6g}") if isinstance(value, float) else fmt(value)))
    timings = meta.get("timings") or {}
    if not isinstance(timings, dict):
        timings = {}
    for k, v in timings.items():
        if k.endswith("_s"):
            items.append((f"time {k[:-2]} [s]", fmt(v, 3)))
        else:
            items.append((k, fmt(v)))
    # wall time: the pipeline's measured total if recorded, else compile + loop
    wall = meta.get("wall_s", timings.get("wall_s"))
    if wall is None and any(k in timings for k in ("compile_s", "loop_s")):
        wall = float(timings.get("compile_s") or 0.0) + float(timings.get("loop_s") or 0.0)
    if isinstance(wall, (int, float)):
        items.append(("wall time [s]", fmt(float(wall), 3)))
    counters = meta.get("counters") or {}
    if isinstance(counters, dict):
        for k, v in counters.items():
            items.append((k, fmt(v)))
    if run.has_trajectory:
        try:
            if run.n_frames:
                items.append(("seeds left at the end", fmt(int(run.frame(-1).alive.sum()))))
        except ReportError:
            pass
    versions = meta.get("versions") or {}
    if isinstance(versions, dict):
        for k, v in versions.items():
            items.append((f"version {k}", esc(v)))
    return _kv_table(items)


def write_report(
    run_dir,
    formats=None,
    fps: float = DEFAULT_FPS,
    size=DEFAULT_SIZE,
    *,
    stride: int = 1,
    max_frames: int | None = None,
    standard: str | None = None,
    color_by: str = "speed",
    anim_note: str | None = None,
    problems: list | None = None,
) -> Path:
    """Make stats.json, the plots, the animations and `report.html` in the run directory.

    Args:
        run_dir: path or RunDir.
        formats: animation formats ("mp4", "gif"); default run.json's report.formats, else both.
            An empty list skips the animation.
        fps: animation frame rate; size: (width, height) [px]; stride, max_frames: frame
            selection (see `reports.animate.write_animations`).
        standard: threshold table (default report.standard or JB/T 10293).
        color_by: "speed" or "kind".
        anim_note: what the animation section says when no animation is made (default
            "no animation requested"), e.g. why it was skipped.
        problems: if a list, the one-line reasons of the parts not built (statistics, animation)
            are appended to it, for a caller to show beside the page that holds them.
    Returns:
        the path of report.html.
    Raises:
        ReportError: the run directory is missing or its run.json is corrupt. Problems of one
        part (no events, no frames, bad report settings) are written into the page instead.
    """
    run = open_run(run_dir)
    out = Path(run.path)
    if formats is None:  # the scene's (an empty list: no animation), else both
        formats = run.report.get("formats")
        if formats is None:
            formats = ["mp4", "gif"]
    formats = [str(f).lower() for f in formats]
    stats, stats_error = None, None
    try:
        stats = write_stats(run, standard=standard)
    except ReportError as exc:
        stats_error = str(exc)
        # the statistics and plots of an earlier report no longer describe this run's events
        (Path(run.path) / STATS_JSON).unlink(missing_ok=True)
        for name in PLOT_FILES.values():
            (Path(out) / name).unlink(missing_ok=True)
    plots = write_plots(stats, out) if stats else {}
    anims, anim_error = {}, None
    if formats:
        try:
            if not run.has_trajectory or run.n_frames == 0:
                raise ReportError(f"{run.path}: no frames in the trajectory to animate")
            anims = write_animations(run, out, formats=formats, fps=fps, size=size,
                                     stride=stride, max_frames=max_frames, color_by=color_by)
        except ReportError as exc:
            anim_error = str(exc)
    if problems is not None:
        problems.extend(f"{what} not built: {' '.join(err.split())}"
                        for what, err in (("statistics", stats_error), ("animation", anim_error)) if err)

    title = f"seedsim report — {run.name}"
    parts = [f"<h1>{esc(title)}</h1>"]
    status = run.status
    banner = {"finished": "Run finished."}.get(status, f"Run {status}.")
    if run.message:
        banner += " " + run.message
    parts.append(f'<div id="status" class="banner {esc(status)}">{esc(banner)}</div>')
    parts.append(_section("summary", "Scene", _summary(run, stats)))
    warns = run.meta.get("warnings") or []
    if warns:  # what cadbridge and the modeler noticed (near gaps, damaged files, overrides, ...)
        items = "".join(f"<li>{esc(w)}</li>" for w in warns)
        parts.append(_section("warnings", f"Drawing and scene warnings ({len(warns)})",
                              f"<ul>{items}</ul>"))

    if anims.get("mp4") or anims.get("gif"):
        media = []
        if anims.get("mp4"):
            media.append(f'<video controls loop muted playsinline src="{data_uri(anims["mp4"])}">'
                         "</video>")
        if anims.get("gif") and anims.get("mp4"):
            # The MP4 is embedded; the GIF of the same frames is ~10x larger, so it stays a file
            # beside the page instead of making the page unwieldy to open or send.
            media.append(f'<p class="note">The GIF version is {esc(Path(anims["gif"]).name)} '
                         "beside this page.</p>")
        elif anims.get("gif"):
            media.append(f'<img class="anim" alt="animation (GIF)" src="{data_uri(anims["gif"])}">')
        media.append(f'<p class="note">{anims["frames"]} frames at {fps:g} fps; seeds drawn as '
                     "their superellipse outlines, coloured by "
                     f"{'speed' if color_by == 'speed' else 'seed kind'}.</p>")
        anim_html = "\n".join(media)
    else:
        anim_html = f'<p class="note">{esc(anim_error or anim_note or "no animation requested")}</p>'
    parts.append(_section("animation", "Animation", anim_html))

    if stats:
        thr = stats["thresholds"]
        head = [
            f'<p>Status: <b>{esc(stats["status"])}</b>. Sensor '
            f'<b>{esc(stats["sensor"]["name"] or stats["sensor"]["index"])}</b>, '
            f'{stats["n_events"]} seed{"" if stats["n_events"] == 1 else "s"} counted '
            f'({esc(stats["settings"]["direction_rule"])}), '
            f'{stats["n_spacings"]} spacing{"" if stats["n_spacings"] == 1 else "s"}, '
            f'Xr = {stats["xr_m"] * 100:.2f} cm, '
            f'cell period {stats["cell_period_s"] * 1000:.2f} ms.</p>',
            stats_table(stats),
            f'<p class="note">Limits: {esc(thr["standard"])} ({esc(thr["title"])}), '
            f'{esc(thr["band"] or "")}. Source: {esc(thr["source"])}. '
            f'{"Verified" if thr["verified"] else "Not verified against the standard text"}.</p>',
            '<p class="note">Classes relative to the theoretical spacing Xr (ISO 7256-1): '
            "multiple x ≤ 0.5 Xr, single 0.5 Xr &lt; x ≤ 1.5 Xr, miss x &gt; 1.5 Xr.</p>",
        ]
        for note in stats.get("notes", []):
            head.append(f'<p class="note">{esc(note)}</p>')
        parts.append(_section("statistics", "Seeding uniformity", "\n".join(head)))
        cells = stats["cells"]
        rows = "".join(
            f'<tr><td>{esc(k if k != "3+" else "≥3")}</td><td class="num">{cells["counts"][k]}</td>'
            f'<td class="num">{fmt(cells["percent"][k])}</td></tr>'
            for k in ("0", "1", "2", "3+")
        )
        parts.append(_section(
            "cells", "Seeds per cell",
            f"<table><tr><th>seeds</th><th>cells</th><th>share [%]</th></tr>{rows}</table>"
            f'<p class="note">{cells["n_windows"]} cell windows of one cell period, phase chosen '
            "to keep arrivals away from window edges.</p>",
        ))
        imgs = "".join(f'<img class="plot" alt="{esc(name)}" src="{data_uri(p)}">'
                       for name, p in plots.items())
        parts.append(_section("plots", "Plots", f'<div class="grid">{imgs}</div>'))
    else:
        msg = f'<p class="fail">{esc(stats_error)}</p>'
        parts.append(_section("statistics", "Seeding uniformity", msg))
        parts.append(_section("cells", "Seeds per cell", msg))
        parts.append(_section("plots", "Plots", '<p class="note">no statistics, no plots</p>'))
    jams = run.meta.get("jams") or []
    if jams:
        rows = "".join(
            f'<tr><td class="num">{fmt(j.get("seed"))}</td><td class="num">{fmt(j.get("t"), 4)}</td>'
            f'<td class="num">{fmt(1e3 * j.get("x", float("nan")), 2)}</td>'
            f'<td class="num">{fmt(1e3 * j.get("y", float("nan")), 2)}</td>'
            f'<td>{esc(j.get("message", ""))}</td></tr>' for j in jams)
        parts.append(_section(
            "jams", f"Jammed seeds ({len(jams)}: {esc(jam_summary(jams))})",
            '<p class="note">Seeds pressed deeper than the watchdog allows (20 % of their smaller '
            'semi-axis), taken out of the run (on_jam = "remove"): in a real meter these are '
            'crushed or cut. Between two parts, the place shows where the drawing pinches them; '
            'against one moving part, a cell edge or the rim drove them into the seed mass (a '
            'sharp edge, or a hopper throat that packs the seeds).</p>'
            f"<table><tr><th>seed</th><th>t [s]</th><th>x [mm]</th><th>y [mm]</th><th>what</th></tr>"
            f"{rows}</table>"))
    parts.append(_section("counters", "Run counters", _counters(run)))
    path = out / REPORT_HTML
    tmp = out / (REPORT_HTML + ".tmp")
    tmp.write_text(page(title, "\n".join(parts)), encoding="utf-8")
    tmp.replace(path)
    return path
