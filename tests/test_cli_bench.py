"""`seedsim bench ...` runs and prints rows of the documented form (speed is never asserted here)."""

from __future__ import annotations

import json
import os
import subprocess
import sys


def bench(*args):
    env = dict(os.environ, MPLBACKEND="Agg")
    r = subprocess.run([sys.executable, "-m", "seedsim.cli", "bench", *map(str, args)],
                       capture_output=True, text=True, timeout=600, env=env)
    assert r.returncode == 0, r.stderr
    def no_nan(name):  # JSON has no NaN / Infinity: a strict parser (Node's) refuses them
        raise AssertionError(f"bench --json printed {name}")

    return json.loads(r.stdout, parse_constant=no_nan)


def test_bench_speed_rows_have_the_documented_keys():
    rows = bench("speed", "--quick", "--n", 1000, "--threads", 1, "--repeat", 2, "--json")
    scenes = {r["scene"] for r in rows}
    assert scenes == {"discs-falling", "discs-dense", "superellipses-falling", "superellipses-dense"}
    for r in rows:
        assert set(r) == {"scene", "n", "threads", "steps", "wall_s", "cpu_s",
                          "particle_steps_per_cpu_s"}
        assert r["n"] == 1000 and r["threads"] == 1 and r["steps"] > 0
        assert abs(r["particle_steps_per_cpu_s"] * r["cpu_s"] / (r["n"] * r["steps"]) - 1) < 1e-9


def test_bench_contact_covers_every_method_and_tolerance(tmp_path):
    from solver.contact import METHODS

    rows = bench("contact", "--pairs", 200, "--json", "--plot", tmp_path / "c.png")
    methods = {r["method"] for r in rows}
    assert methods >= {"paper", "intersection", "mtd"}
    assert methods <= set(METHODS)
    for r in rows:
        assert r["n_pairs"] == 200 and r["ns_per_contact"] > 0
        if r["method"] == "intersection":
            assert r["failures"] == 0 and r["false_contacts"] == 0
    assert (tmp_path / "c.png").read_bytes()[:4] == b"\x89PNG"


def test_bench_contact_families_prints_one_row_per_cell():
    rows = bench("contact", "--families", "--pairs", 48, "--json")
    assert rows[0]["i"] == "all" and rows[0]["n"] == 48 and len(rows) == 17
    assert all(r["ns_per_contact"] > 0 for r in rows)
    r = subprocess.run([sys.executable, "-m", "seedsim.cli", "bench", "contact", "--families", "--engine"],
                       capture_output=True, text=True, timeout=120)
    assert r.returncode != 0 and "choose one" in r.stderr and "Traceback" not in r.stderr
