"""Comparison of several runs (design variants): one table, overlaid histograms, index bars.

`write_comparison(run_dirs, out_dir)` writes into `out_dir`:
    comparison.json   per run: label, path, status, message (why a failed or interrupted run
                      stopped), error (if unusable), stopped_at_s and
                      duration_s (a run stopped by --max-steps, which says "finished"), the indices
                      (quality_of_feed_index, multiples_index, miss_index, precision,
                      precision_cv_mean, gbt6973 cv_qualified, flow cv, seeds-per-cell shares),
                      xr_m, n_events, checks (pass/fail against the standard), jammed (seeds
                      taken out jammed, run.json "jams"; None if not recorded), tail_gap_s and
                      last_seed_s (a meter that stopped delivering: stats.json tail_gap_s)
                      with `groups` (replicates of one design, e.g. a sweep's `seeds`), also
                      "variants": per group its runs, the seeds counted per run, jammed, and per
                      index the values, mean, sample standard deviation (n - 1; None for one
                      run), min and max over the runs with meaningful statistics (`aggregate`)
    comparison_hist.png, comparison_indices.png (with groups: the means with +-1 SD bars and
                      each replicate as a dot)
    comparison.html   self-contained (base64 images, inline CSS)
Statistics are recomputed from each run's events and run.json's report settings (nothing is
written into the run directories). A run that cannot be read is listed with its error and does
not stop the others (nor enter its group's figures).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from reports import ReportError
from reports.html import data_uri, esc, fmt, page
from reports.plots import new_figure, save_figure, spacing_counts
from reports.run_io import open_run, stopped_early, write_json_atomic
from reports.stats import compute_stats, record_end, report_settings

__all__ = ["write_comparison", "collect", "aggregate", "INDEX_KEYS", "GROUP_KEYS"]

# Plot titles stay ASCII/Latin: matplotlib's bundled fonts have no CJK glyphs (the HTML table
# carries the Chinese names).
INDEX_KEYS = (
    ("quality_of_feed_index", "quality of feed index [%]"),
    ("multiples_index", "multiples index [%]"),
    ("miss_index", "miss index [%]"),
    ("precision", "precision s2/Xr [%]"),
)


#: indices summarised over a group's replicates (``aggregate``): comparison.json key -> HTML title
GROUP_KEYS = (
    ("quality_of_feed_index", "QFI [%]"),
    ("multiples_index", "multiples [%]"),
    ("miss_index", "miss [%]"),
    ("precision", "precision [%]"),
    ("cv_qualified", "CV qualified [%]"),
)


def _label(run, given: str | None) -> str:
    if given:
        return given
    meta = run.meta
    for key in ("label", "variant_name", "name"):
        if isinstance(meta.get(key), str) and meta[key]:
            return meta[key]
    variant = meta.get("variant")
    if isinstance(variant, dict) and variant:
        return ", ".join(f"{k}={v}" for k, v in variant.items())
    return run.path.name


def collect(run_dirs, labels=None, standard: str | None = None) -> list[dict]:
    """Statistics of each run as comparison rows (see the module docstring); `stats` holds the
    full statistics dict (not written to comparison.json)."""
    rows = []
    labels = list(labels) if labels is not None else [None] * len(run_dirs)
    if len(labels) != len(run_dirs):
        raise ReportError(f"comparison: {len(labels)} labels for {len(run_dirs)} runs")
    for path, label in zip(run_dirs, labels):
        row = {"label": label or Path(str(path)).name, "path": str(path), "status": "unreadable",
               "error": None, "stats": None, "jammed": None}
        try:
            run = open_run(path)
            row["label"] = _label(run, label)
            row["status"] = run.status
            if run.status in ("failed", "interrupted") and run.message:
                row["message"] = str(run.message)  # why: the table says it under the rows
            if run.status == "finished" and stopped_early(run.meta):  # at --max-steps
                row["stopped_at_s"] = float(run.meta.get("t_end") or 0.0)
                row["duration_s"] = float(run.meta.get("duration") or 0.0)
            cfg = report_settings(run)
            names = run.sensor_names if run.has_trajectory else []
            st = compute_stats(
                run.events(), forward_speed_kmh=cfg["forward_speed_kmh"], cells=cfg["cells"],
                wheel_rpm=cfg["wheel_rpm"], release_rate=cfg["release_rate"],
                sensor=cfg["sensor"], sensor_names=names,
                sensor_lines=run.sensor_line if run.has_trajectory else None,
                direction=cfg["direction"], standard=standard or cfg["standard"],
                flow_window=cfg["flow_window"], t_end=record_end(run.meta),
            )
            row["stats"] = st
            jams = run.meta.get("jams")
            row["jammed"] = len(jams) if isinstance(jams, list) else None
            run.close()
        except ReportError as exc:
            row["error"] = str(exc)
        rows.append(row)
    return rows


def _all_pass(checks) -> bool | None:
    """The run's verdict over the standard's checks: False when any check fails (even if another
    could not be computed), True when every one passes, None when none fails but one is n/a."""
    verdicts = [c["pass"] for c in checks or ()]
    if any(v is False for v in verdicts):
        return False
    if verdicts and all(v is True for v in verdicts):
        return True
    return None


def _distinct_labels(rows) -> None:
    """Runs that share a label (two sweeps' "rpm45") get their parent folder added, then a number,
    so that no two rows of the table read the same."""
    for attempt in range(2):
        count = {}
        for r in rows:
            count[r["label"]] = count.get(r["label"], 0) + 1
        clash = {lab for lab, n in count.items() if n > 1}
        if not clash:
            return
        for k, r in enumerate(rows):
            if r["label"] in clash:
                r["label"] = (f"{r['label']} ({Path(r['path']).resolve().parent.name})" if attempt == 0
                              else f"{r['label']} #{k + 1}")


def _summary_row(row: dict) -> dict:
    st = row["stats"]
    out = {k: row[k] for k in ("label", "path", "status", "error", "jammed")}
    if "message" in row:
        out["message"] = row["message"]
    if "stopped_at_s" in row:
        out["stopped_at_s"] = row["stopped_at_s"]
        out["duration_s"] = row["duration_s"]
    if st is None:
        return out
    out.update(
        stats_status=st["status"],
        xr_m=st["xr_m"],
        n_events=st["n_events"],
        n_spacings=st["n_spacings"],
        quality_of_feed_index=st["quality_of_feed_index"],
        multiples_index=st["multiples_index"],
        miss_index=st["miss_index"],
        precision=st["precision"],
        precision_cv_mean=st["precision_cv_mean"],
        cv_qualified=st["gbt6973"]["cv_qualified"],
        flow_cv=st["flow"]["cv"],
        cells_percent=st["cells"]["percent"],
        standard=st["thresholds"]["standard"],
        checks=st["checks"],
        all_pass=_all_pass(st["checks"]),
        tail_gap_s=st.get("tail_gap_s"),
        last_seed_s=st["event_times"][-1] if st["event_times"] else None,
    )
    return out


def aggregate(summary: list[dict], groups) -> list[dict]:
    """Per group (in order of first appearance) of the comparison rows ``summary`` (``_summary_row``,
    one group name per row): its labels; ``n_runs``; ``n_usable``, the runs whose statistics were
    computed; ``n_meaningful``, those of them with statistics status "ok" (at least 3 seeds
    counted); ``n_events``, the seeds counted over the usable runs, and ``events_per_run``, their
    spread per usable run (a run that stopped sowing, e.g. a hopper that bridged, shows here);
    ``jammed`` over the usable runs (None when no run logged jams); and for each of
    ``GROUP_KEYS`` the spread over the meaningful runs' values. A spread is {"values", "n",
    "mean", "sd", "min", "max"}: sd the sample standard deviation (n - 1), None below two values;
    the others None without values."""
    if len(groups) != len(summary):
        raise ReportError(f"comparison: {len(groups)} groups for {len(summary)} runs")
    order: list = []
    members: dict = {}
    for row, g in zip(summary, groups):
        if g not in members:
            order.append(g)
            members[g] = []
        members[g].append(row)
    out = []
    for g in order:
        rows = members[g]
        ok = [r for r in rows if not r.get("error") and "quality_of_feed_index" in r]
        good = [r for r in ok if r.get("stats_status") == "ok"]
        jams = [r["jammed"] for r in ok if r.get("jammed") is not None]
        out.append({
            "label": g, "runs": [r["label"] for r in rows], "n_runs": len(rows),
            "n_usable": len(ok), "n_meaningful": len(good), "n_events": sum(r["n_events"] for r in ok),
            "events_per_run": _spread([r["n_events"] for r in ok]),
            "jammed": sum(jams) if jams else None,
            "indices": {key: _spread([r[key] for r in good if r.get(key) is not None])
                        for key, _ in GROUP_KEYS},
        })
    return out


def _spread(values) -> dict:
    vals = [float(v) for v in values]
    arr = np.asarray(vals)
    return {"values": vals, "n": len(vals),
            "mean": float(arr.mean()) if vals else None,
            "sd": float(arr.std(ddof=1)) if len(vals) >= 2 else None,
            "min": float(arr.min()) if vals else None,
            "max": float(arr.max()) if vals else None}


def _plot_hist(rows, path) -> Path:
    fig = new_figure(7.0, 4.0)
    ax = fig.add_subplot(1, 1, 1)
    drawn = 0
    for row in rows:
        st = row["stats"]
        if not st or not st["spacings"]:
            continue
        edges, counts = spacing_counts(np.asarray(st["spacings"]) / st["xr_m"], 0.1, 3.5)
        ax.stairs(counts / (counts.sum() * 0.1), edges, lw=1.5, label=row["label"])
        drawn += 1
    for b in (0.5, 1.5):
        ax.axvline(b, color="black", ls="--", lw=1)
    ax.set_xlabel("spacing / Xr (values above 3.5 in the last bin)")
    ax.set_ylabel("density")
    ax.set_title("Spacing distributions")
    if drawn:
        ax.legend(fontsize=8)
    fig.tight_layout()
    return save_figure(fig, path)


def _index_bars(labels, bars, path, title_note="") -> Path:
    """Four panels (``INDEX_KEYS``) of one bar per label: ``bars[key]`` = [(value or None, sd or
    None, dots)] per label; an error bar where sd is given, each of ``dots`` drawn as a dot."""
    fig = new_figure(9.0, 6.0)
    x = np.arange(len(labels))
    for k, (key, title) in enumerate(INDEX_KEYS):
        ax = fig.add_subplot(2, 2, k + 1)
        vals = [b[0] for b in bars[key]]
        sds = [b[1] or 0.0 for b in bars[key]]
        heights = [v if v is not None else 0.0 for v in vals]
        # an index is a percentage: the bar of one SD stops at 0 % (8 ± 14 % is not -6 %)
        err = [[min(sd, h) for sd, h in zip(sds, heights)], sds]
        ax.bar(x, heights, yerr=err if any(sds) else None,
               capsize=3, color=["#1f77b4" if v is not None else "#cccccc" for v in vals])
        for xi, (v, sd, dots) in zip(x, bars[key]):
            if dots:
                ax.plot([xi + 0.15] * len(dots), dots, ".", color="#d62728", ms=5)
            top = max([(v or 0.0) + (sd or 0.0)] + list(dots))
            ax.text(xi, top, "—" if v is None else f"{v:.1f}", ha="center", va="bottom", fontsize=7)
        ax.set_title(title + title_note, fontsize=9)
        ax.set_xticks(x)
        ax.set_xticklabels(labels, rotation=30, ha="right", fontsize=7)
    fig.tight_layout()
    return save_figure(fig, path)


def _plot_indices(rows, path) -> Path:
    """One bar per run."""
    bars = {key: [((r["stats"] or {}).get(key), None, []) for r in rows] for key, _ in INDEX_KEYS}
    return _index_bars([r["label"] for r in rows], bars, path)


def _plot_group_indices(variants, path) -> Path:
    """The groups' means with +-1 SD bars, each replicate's value as a dot."""
    bars = {key: [(v["indices"][key]["mean"], v["indices"][key]["sd"], v["indices"][key]["values"])
                  for v in variants] for key, _ in INDEX_KEYS}
    return _index_bars([v["label"] for v in variants], bars, path, " (mean, ±1 SD, runs)")


def write_comparison(run_dirs, out_dir, *, labels=None, standard: str | None = None,
                     groups=None) -> Path:
    """Compare runs side by side (see the module docstring).

    Args:
        run_dirs: sequence of run-directory paths; out_dir: where the comparison goes.
        labels: one label per run (default run.json's label/variant, else the directory name).
        standard: threshold table for every run (default each run's report.standard).
        groups: one group name per run (replicates of one design share it), or None.
    Returns:
        the path of comparison.html.
    """
    run_dirs = list(run_dirs)
    if not run_dirs:
        raise ReportError("comparison: no run directories given")
    seen = {}
    for p in run_dirs:
        key = Path(p).resolve()
        if key in seen:
            also = "" if str(seen[key]) == str(p) else f" (as {seen[key]} too)"
            raise ReportError(f"comparison: {p} is given twice{also}")
        seen[key] = p
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ReportError(f"comparison: {out} is a file, not a directory (-o)")
    if (out / "run.json").exists():
        raise ReportError(f"comparison: {out} is a run directory; write the comparison elsewhere (-o)")
    if out.is_dir() and not (out / "comparison.json").exists() and any(out.iterdir()):
        raise ReportError(f"comparison: {out} is a folder of other files (no comparison.json); "
                          f"write the comparison into a new or empty one (-o)")
    out.mkdir(parents=True, exist_ok=True)
    rows = collect(run_dirs, labels, standard)
    _distinct_labels(rows)
    summary = [_summary_row(r) for r in rows]
    variants = aggregate(summary, list(groups)) if groups is not None else None
    data = {"runs": summary}
    if variants is not None:
        data["variants"] = variants
    write_json_atomic(out / "comparison.json", data)
    hist = _plot_hist(rows, out / "comparison_hist.png")
    if variants is not None:
        bars = _plot_group_indices(variants, out / "comparison_indices.png")
    else:
        bars = _plot_indices(rows, out / "comparison_indices.png")

    head = ("<tr><th>run</th><th>status</th><th>seeds</th><th>Xr [cm]</th><th>QFI [%]</th>"
            "<th>multiples [%]</th><th>miss [%]</th><th>precision [%]</th>"
            "<th>CV qualified [%]</th><th>cells 0/1/2/≥3 [%]</th><th>jammed</th><th>standard</th></tr>")
    body = []
    for s in summary:
        status = s["status"]
        if "stopped_at_s" in s:
            status = (f"stopped at {s['stopped_at_s']:.4g} s of {s['duration_s']:g} s "
                      f"(--max-steps)")
        if s.get("error") or "quality_of_feed_index" not in s:
            body.append(f"<tr><td>{esc(s['label'])}</td><td>{esc(status)}</td>"
                        f'<td colspan="10" class="fail">{esc(s.get("error"))}</td></tr>')
            continue
        checks = {c["index"]: c["pass"] for c in s["checks"]}
        meaningful = s.get("stats_status", "ok") == "ok"
        if not meaningful:  # two seeds' one spacing is not a QFI of 100 %: say so in the row
            status = f"{status}; {s['stats_status']}"
        if s.get("tail_gap_s"):  # a QFI of 100 % from a meter that stopped sowing half-way
            status = (f"{status}; no seed after t = {s['last_seed_s']:.3g} s (the last "
                      f"{s['tail_gap_s']:.3g} s)")

        def cell(key, value):
            ok = checks.get(key)
            cls = "" if ok is None else (' class="num pass"' if ok else ' class="num fail"')
            if not meaningful:
                return f'<td class="num note">({fmt(value)})</td>'
            return f"<td{cls or ' class=num'}>{fmt(value)}</td>"

        cp = s["cells_percent"]
        cells = "/".join("—" if cp[k] is None else f"{cp[k]:.0f}" for k in ("0", "1", "2", "3+"))
        body.append(
            f"<tr><td>{esc(s['label'])}</td><td>{esc(status)}</td>"
            f'<td class="num">{s["n_events"]}</td><td class="num">{fmt(s["xr_m"] * 100)}</td>'
            + cell("quality_of_feed_index", s["quality_of_feed_index"])
            + cell("multiples_index", s["multiples_index"])
            + cell("miss_index", s["miss_index"])
            + cell("precision", s["precision"])
            + cell("gbt6973.cv_qualified", s["cv_qualified"])
            + f"<td>{cells}</td><td class=\"num\">{fmt(s['jammed'])}</td>"
            f"<td>{esc(s['standard'])}</td></tr>"
        )
    why = "".join(f"<li>{esc(s['label'])} ({esc(s['status'])}): {esc(s['message'])}</li>"
                  for s in summary if s.get("message"))
    html = (
        "<h1>seedsim comparison</h1>"
        + (_variants_html(variants) if variants is not None else "")
        + f'<section id="table"><h2>Indices</h2><table>{head}{"".join(body)}</table>'
        + (f'<p class="note">Runs that did not finish, and why:</p><ul>{why}</ul>' if why else "")
        + '<p class="note">Green / red: within / outside the standard\'s limit for that run\'s Xr. '
        "Classes relative to Xr: multiple ≤ 0.5 Xr, miss &gt; 1.5 Xr.</p></section>"
        f'<section id="histograms"><h2>Spacing distributions</h2>'
        f'<img class="plot" alt="histograms" src="{data_uri(hist)}"></section>'
        f'<section id="indices"><h2>Indices per run</h2>'
        f'<img class="plot" alt="indices" src="{data_uri(bars)}"></section>'
    )
    path = out / "comparison.html"
    path.write_text(page("seedsim comparison", html), encoding="utf-8")
    return path


def _variants_html(variants) -> str:
    """The groups' table: mean +- SD [min-max] of each index over the replicates."""
    head = ("<tr><th>variant</th><th>runs with statistics</th><th>seeds counted per run</th>"
            + "".join(f"<th>{esc(t)}</th>" for _, t in GROUP_KEYS) + "<th>jammed</th></tr>")

    def cell(s, digits=2):
        if s["mean"] is None:
            return '<td class="num">—</td>'
        sd = "" if s["sd"] is None else f" ± {fmt(s['sd'], digits)}"
        rng = "" if s["n"] < 2 else f" [{fmt(s['min'], digits)}–{fmt(s['max'], digits)}]"
        return f'<td class="num">{fmt(s["mean"], digits)}{sd}{rng}</td>'

    body = "".join(
        f"<tr><td>{esc(v['label'])}</td><td class=\"num\">{v['n_meaningful']} of {v['n_runs']}</td>"
        + cell(v["events_per_run"], 1)
        + "".join(cell(v["indices"][k]) for k, _ in GROUP_KEYS)
        + f"<td class=\"num\">{fmt(v['jammed'])}</td></tr>"
        for v in variants)
    return (f'<section id="variants"><h2>Variants over their replicates</h2><table>{head}{body}</table>'
            '<p class="note">Mean ± sample standard deviation [min–max] over each variant\'s runs '
            "(one per seed); a run of a few seconds counts 10–20 seeds, so single runs differ by "
            "a seed or two. A run that counted fewer than 3 seeds (a hopper that bridged, a jam) "
            "enters the seeds per run but not the indices. Every run is in the table below.</p>"
            "</section>")
