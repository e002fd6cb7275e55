"""seedsim.bench_contact on a small sample: the rows it reports are complete and consistent."""

import math

import numpy as np

from seedsim import bench_contact


def test_bench_rows_small(tmp_path):
    rows = bench_contact.run(tols=(1e-8,), n_pairs=64, seed=3, repeat=1, n_check=2)
    assert [r["method"] for r in rows] == ["paper", "intersection", "mtd"]
    keys = {"method", "tol", "ns_per_contact", "ns_per_contact_warm", "overlap_rel_err_median",
            "overlap_rel_err_max", "normal_err_deg_max", "failures", "missed", "fallbacks", "ns_per_apart",
            "false_contacts"}
    for r in rows:
        assert keys <= set(r)
        assert r["ns_per_contact"] > 0 and r["false_contacts"] == 0
    inter = rows[1]
    assert inter["failures"] == 0 and inter["missed"] == 0
    assert inter["overlap_rel_err_max"] < 1e-4 and math.isfinite(inter["ns_per_contact_warm"])
    assert math.isnan(rows[0]["ns_per_contact_warm"])  # the paper has no warm start
    assert "intersection" in bench_contact.format_table(rows)
    out = bench_contact.plot(rows, tmp_path / "bench.png")
    assert out.exists() and out.stat().st_size > 1000


def test_make_pairs_overlap_as_requested():
    from solver.contact import contact_batch

    pi, si, pj, sj, frac = bench_contact.make_pairs(200, seed=1)
    r = contact_batch(pi, si, pj, sj, method="mtd", tol=1e-12)
    assert (r.overlap > 0).all()
    # the MTD depth never exceeds the penetration along the approach direction
    size = np.minimum(si[:, 1], sj[:, 1])
    assert (r.overlap <= frac * size * (1 + 1e-6) + 1e-12).all()


def test_engine_warm_reports_the_engine_call_sequence():
    """The engine-setting warm benchmark runs a small settled pile: most contacts stay warm, and
    the rows are complete (speed itself is recorded in BENCHMARKS.md, never asserted)."""
    r = bench_contact.engine_warm(n=200, pre_steps=12000, repeat=1)
    assert r["pairs"] > r["contacts"] > 50
    assert 0.0 <= r["cold_fraction"] < 0.2
    assert math.isfinite(r["ns_per_warm_contact"]) and r["ns_per_warm_contact"] > 0.0
    assert math.isfinite(r["ns_per_apart_pair"]) and r["ns_per_apart_pair"] > 0.0
    # the same contacts solved cold agree with the warm solves to well within the tests' 1e-6
    assert math.isfinite(r["ns_per_cold_contact"]) and r["ns_per_cold_contact"] > 0.0
    assert r["warm_cold_overlap_rel_diff_max"] < 1e-6


def test_seeds_mix_holds_the_preset_shapes_and_overlaps():
    """--mix seeds: discs, ellipses to 1:3 and n = 3, 4 superellipses (what the seed presets use),
    every pair overlapping; an unknown mix is refused with one line."""
    from solver.contact import contact_batch

    pi, si, pj, sj, frac = bench_contact.make_pairs(160, seed=2, mix="seeds")
    for s in (si, sj):
        assert set(np.unique(s[:, 2:])) == {2.0, 3.0, 4.0}
        assert (s[:, 2] == s[:, 3]).all() and (s[:, 0] / s[:, 1] <= 3.0 + 1e-12).all()
        assert ((s[:, 0] == s[:, 1]) & (s[:, 2] == 2.0)).any()  # discs are in
    r = contact_batch(pi, si, pj, sj, method="mtd", tol=1e-12)
    assert (r.overlap > 0).all()
    rows = bench_contact.run(methods=["intersection"], tols=(1e-10,), n_pairs=48, seed=2, repeat=1,
                             n_check=1, mix="seeds")
    assert rows[0]["mix"] == "seeds" and rows[0]["failures"] == 0 and rows[0]["missed"] == 0
    import pytest

    with pytest.raises(ValueError, match="mix 'x'"):
        bench_contact.make_pairs(4, mix="x")


def test_family_rows_cover_every_cell_once():
    """``families``: one row over all pairs, then one per (family of i, family of j) cell, each cell
    holding exactly the pairs of ``make_pairs``'s k % 4, (k // 4) % 4 families."""
    rows = bench_contact.families(n_pairs=64, seed=3, repeat=1)
    assert (rows[0]["i"], rows[0]["j"], rows[0]["n"]) == ("all", "all", 64)
    cells = [(r["i"], r["j"]) for r in rows[1:]]
    assert len(cells) == 16 and len(set(cells)) == 16
    assert {c[0] for c in cells} == set(bench_contact.FAMILIES)
    assert sum(r["n"] for r in rows[1:]) == 64
    for r in rows:
        assert r["ns_per_contact"] > 0 and r["ns_per_apart"] > 0
