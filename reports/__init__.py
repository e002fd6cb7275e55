"""Reports: read a run directory; statistics, plots, animations, HTML, comparisons, export.

`reports.run_io` is the only code that knows the run-directory format (ARCHITECTURE.md §4):
`RunWriter` writes it while a simulation runs, `RunDir` / `open_run` read it back. Everything
else here works from a run directory alone, so a report can be rebuilt without rerunning.

Heavy modules (h5py, matplotlib, imageio) are imported lazily: `import reports` is cheap, and
`reports.write_report` etc. resolve on first use.
"""

from __future__ import annotations

import importlib

__all__ = [
    "ReportError",
    "RunWriter",
    "RunDir",
    "open_run",
    "compute_stats",
    "write_stats",
    "write_plots",
    "write_animations",
    "write_report",
    "write_comparison",
    "export_vtk",
    "export_csv",
]


class ReportError(Exception):
    """A run directory, its settings or a report request is unusable. The message is one line
    naming the file or key and what was expected."""


_LAZY = {
    "RunWriter": "run_io",
    "RunDir": "run_io",
    "open_run": "run_io",
    "compute_stats": "stats",
    "write_stats": "stats",
    "write_plots": "plots",
    "write_animations": "animate",
    "write_report": "html",
    "write_comparison": "compare",
    "export_vtk": "export",
    "export_csv": "export",
}


def __getattr__(name: str):
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'reports' has no attribute {name!r}")
    value = getattr(importlib.import_module(f"reports.{module}"), name)
    globals()[name] = value
    return value
