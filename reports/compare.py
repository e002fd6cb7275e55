"""Comparison of several runs (design variants): one table, overlaid histograms, index bars.

`write_comparison(run_dirs, out_dir)` writes into `out_dir`:
    comparison.json   per run: label, path, status, error (if unusable), the indices
                      (quality_of_feed_index, multiples_index, miss_index, precision,
                      precision_cv_mean, gbt6973 cv_qualified, flow cv, seeds-per-cell shares),
                      xr_m, n_events, checks (pass/fail against the standard), jammed (seeds
                      taken out pinched between parts, run.json "jams"; None if not recorded)
    comparison_hist.png, comparison_indices.png
    comparison.html   self-contained (base64 images, inline CSS)
Statistics are recomputed from each run's events and run.json's report settings (nothing is
written into the run directories). A run that cannot be read is listed with its error and does
not stop the others.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from reports import ReportError
from reports.html import data_uri, esc, fmt, page
from reports.plots import new_figure, save_figure
from reports.run_io import open_run, write_json_atomic
from reports.stats import compute_stats, report_settings

__all__ = ["write_comparison", "collect", "INDEX_KEYS"]

# Plot titles stay ASCII/Latin: matplotlib's bundled fonts have no CJK glyphs (the HTML table
# carries the Chinese names).
INDEX_KEYS = (
    ("quality_of_feed_index", "quality of feed index [%]"),
    ("multiples_index", "multiples index [%]"),
    ("miss_index", "miss index [%]"),
    ("precision", "precision s2/Xr [%]"),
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
            cfg = report_settings(run)
            names = run.sensor_names if run.has_trajectory else []
            st = compute_stats(
                run.events(), forward_speed_kmh=cfg["forward_speed_kmh"], cells=cfg["cells"],
                wheel_rpm=cfg["wheel_rpm"], sensor=cfg["sensor"], sensor_names=names,
                sensor_lines=run.sensor_line if run.has_trajectory else None,
                direction=cfg["direction"], standard=standard or cfg["standard"],
                flow_window=cfg["flow_window"],
            )
            row["stats"] = st
            jams = run.meta.get("jams")
            row["jammed"] = len(jams) if isinstance(jams, list) else None
            run.close()
        except ReportError as exc:
            row["error"] = str(exc)
        rows.append(row)
    return rows


def _summary_row(row: dict) -> dict:
    st = row["stats"]
    out = {k: row[k] for k in ("label", "path", "status", "error", "jammed")}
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
        all_pass=(all(c["pass"] for c in st["checks"])
                  if st["checks"] and all(c["pass"] is not None for c in st["checks"]) else None),
    )
    return out


def _plot_hist(rows, path) -> Path:
    fig = new_figure(7.0, 4.0)
    ax = fig.add_subplot(1, 1, 1)
    bins = np.arange(0.0, 3.55, 0.1)
    drawn = 0
    for row in rows:
        st = row["stats"]
        if not st or not st["spacings"]:
            continue
        r = np.clip(np.asarray(st["spacings"]) / st["xr_m"], 0.0, 3.5)
        ax.hist(r, bins=bins, histtype="step", density=True, lw=1.5, label=row["label"])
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


def _plot_indices(rows, path) -> Path:
    fig = new_figure(9.0, 6.0)
    labels = [r["label"] for r in rows]
    x = np.arange(len(rows))
    for k, (key, title) in enumerate(INDEX_KEYS):
        ax = fig.add_subplot(2, 2, k + 1)
        vals = [(r["stats"] or {}).get(key) for r in rows]
        ax.bar(x, [v if v is not None else 0.0 for v in vals],
               color=["#1f77b4" if v is not None else "#cccccc" for v in vals])
        for xi, v in zip(x, vals):
            ax.text(xi, v or 0.0, "—" if v is None else f"{v:.1f}", ha="center", va="bottom",
                    fontsize=7)
        ax.set_title(title, fontsize=9)
        ax.set_xticks(x)
        ax.set_xticklabels(labels, rotation=30, ha="right", fontsize=7)
    fig.tight_layout()
    return save_figure(fig, path)


def write_comparison(run_dirs, out_dir, *, labels=None, standard: str | None = None) -> Path:
    """Compare runs side by side (see the module docstring).

    Args:
        run_dirs: sequence of run-directory paths; out_dir: where the comparison goes.
        labels: one label per run (default run.json's label/variant, else the directory name).
        standard: threshold table for every run (default each run's report.standard).
    Returns:
        the path of comparison.html.
    """
    run_dirs = list(run_dirs)
    if not run_dirs:
        raise ReportError("comparison: no run directories given")
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    rows = collect(run_dirs, labels, standard)
    summary = [_summary_row(r) for r in rows]
    write_json_atomic(out / "comparison.json", {"runs": summary})
    hist = _plot_hist(rows, out / "comparison_hist.png")
    bars = _plot_indices(rows, out / "comparison_indices.png")

    head = ("<tr><th>run</th><th>status</th><th>seeds</th><th>Xr [cm]</th><th>QFI [%]</th>"
            "<th>multiples [%]</th><th>miss [%]</th><th>precision [%]</th>"
            "<th>CV qualified [%]</th><th>cells 0/1/2/≥3 [%]</th><th>jammed</th><th>standard</th></tr>")
    body = []
    for s in summary:
        if s.get("error") or "quality_of_feed_index" not in s:
            body.append(f"<tr><td>{esc(s['label'])}</td><td>{esc(s['status'])}</td>"
                        f'<td colspan="10" class="fail">{esc(s.get("error"))}</td></tr>')
            continue
        checks = {c["index"]: c["pass"] for c in s["checks"]}

        def cell(key, value):
            ok = checks.get(key)
            cls = "" if ok is None else (' class="num pass"' if ok else ' class="num fail"')
            return f"<td{cls or ' class=num'}>{fmt(value)}</td>"

        cp = s["cells_percent"]
        cells = "/".join("—" if cp[k] is None else f"{cp[k]:.0f}" for k in ("0", "1", "2", "3+"))
        body.append(
            f"<tr><td>{esc(s['label'])}</td><td>{esc(s['status'])}</td>"
            f'<td class="num">{s["n_events"]}</td><td class="num">{fmt(s["xr_m"] * 100)}</td>'
            + cell("quality_of_feed_index", s["quality_of_feed_index"])
            + cell("multiples_index", s["multiples_index"])
            + cell("miss_index", s["miss_index"])
            + cell("precision", s["precision"])
            + cell("gbt6973.cv_qualified", s["cv_qualified"])
            + f"<td>{cells}</td><td class=\"num\">{fmt(s['jammed'])}</td>"
            f"<td>{esc(s['standard'])}</td></tr>"
        )
    html = (
        "<h1>seedsim comparison</h1>"
        f'<section id="table"><h2>Indices</h2><table>{head}{"".join(body)}</table>'
        '<p class="note">Green / red: within / outside the standard\'s limit for that run\'s Xr. '
        "Classes relative to Xr: multiple ≤ 0.5 Xr, miss &gt; 1.5 Xr.</p></section>"
        f'<section id="histograms"><h2>Spacing distributions</h2>'
        f'<img class="plot" alt="histograms" src="{data_uri(hist)}"></section>'
        f'<section id="indices"><h2>Indices per run</h2>'
        f'<img class="plot" alt="indices" src="{data_uri(bars)}"></section>'
    )
    path = out / "comparison.html"
    path.write_text(page("seedsim comparison", html), encoding="utf-8")
    return path
