"""Reports: read a run directory; statistics, plots, animations, HTML, comparisons, export."""
