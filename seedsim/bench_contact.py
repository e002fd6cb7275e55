"""`seedsim bench contact`: run time against error of every particle–particle narrow-phase method.

Pairs: ``n_pairs`` seeded random pairs, i and j each drawn from four families (discs; ellipses up to
aspect 1:5; superellipses n1 == n2 in [1.3, 25]; n1 != n2), seed-sized (semi-axes 1.5–3 mm), random
orientations, j approached along a random direction to a penetration 1e-5 … 20 % of the smaller
semi-minor axis past the touching distance (found by bisection on the MTD sign).

Reference per pair: the same geometry solved far tighter — ``intersection`` at ``REF_TOL`` for the chord
methods (``paper``, ``intersection``), ``mtd`` at ``REF_TOL`` for ``mtd``. The chord reference is itself
checked against the dense-polygon geometry (shapely, 8192-gons) on ``n_check`` pairs; that error is in
every row as ``ref_check_rel_err_max``.

Timings are one thread, the best of ``repeat`` passes over all pairs through the batch kernel
(``solver.contact._contact_many``; compilation is excluded). ``ns_per_contact_warm``: the warm start
after a small relative motion (min(1e-4, 5 % of the penetration) of the size, and as many radians),
restored before each pass.

Row keys: ``method, mix, tol, ns_per_contact, ns_per_contact_warm, overlap_rel_err_median,
overlap_rel_err_max, normal_err_deg_max, warm_overlap_rel_err_max, failures, missed, fallbacks, n_pairs,
ref_check_rel_err_max, ns_per_apart, false_contacts``.

``families(...)``: cold timings per shape family of i and j (where the time goes).

``engine_warm(...)``: the warm start as the engine uses it, on the settled pile of
``seedsim bench speed`` (superellipses A/B = 1.25, n = 3): the pair list and warm data of the
state after ``pre_steps`` steps, every pair moved on by one step of its velocity, then the
engine's own call sequence (``_pp_warm``, the full kernel only when the warm start did not
decide) timed over the contact pairs and over the apart pairs; and the same contact pairs solved
cold (warm data cleared: the full kernel from nothing, as for a new contact), so that warm and cold
compare on the same pairs at the same tolerance (``warm_cold_overlap_rel_diff_max``: the largest
relative difference of their overlaps). ``ns_per_apart`` above times the same pairs moved
apart along their centre line to a gap of 1e-3 … 3e-2 of the size (near misses that pass the box test
of a broad phase); ``false_contacts`` counts those reported in contact. ``failures`` counts code -1; ``missed`` counts pairs reported apart although
the reference overlaps; ``fallbacks`` counts code 2.
"""

from __future__ import annotations

import math
import time

import numpy as np

__all__ = ["run", "engine_warm", "families", "plot", "format_table", "make_pairs", "REF_TOL", "MIXES",
           "FAMILIES"]

#: tolerance of the reference solves
REF_TOL = 1e-14


#: pair mixes: "full" (the test families: real exponents 1.3-25, n1 != n2, aspect to 1:5) and
#: "seeds" (what the seed presets use: discs, ellipses and n = 3, 4 superellipses, aspect to 1:3)
MIXES = ("full", "seeds")


def _shapes_seeds(rng, n, family):
    a = rng.uniform(1.5e-3, 3e-3, n)
    b = a / rng.uniform(1.0, 3.0, n)
    out = np.column_stack([a, b, np.full(n, 2.0), np.full(n, 2.0)])
    out[family == 0, 1] = out[family == 0, 0]
    out[family == 2, 2:] = 3.0
    out[family == 3, 2:] = 4.0
    return out


def _shapes(rng, n, family):
    a = rng.uniform(1.5e-3, 3e-3, n)
    b = a / rng.uniform(1.0, 5.0, n)
    n1 = np.exp(rng.uniform(np.log(1.3), np.log(25.0), n))
    n2 = np.exp(rng.uniform(np.log(1.3), np.log(25.0), n))
    out = np.column_stack([a, b, n1, n2])
    disc = family == 0
    ell = family == 1
    sup = family == 2
    out[disc, 1] = out[disc, 0]
    out[disc | ell, 2:] = 2.0
    out[sup, 3] = out[sup, 2]
    return out


def make_pairs(n_pairs=20000, seed=0, mix="full"):
    """Random overlapping pairs of the mix ``mix`` (``MIXES``).

    Returns:
        ``(pose_i (N, 3), shape_i (N, 4), pose_j (N, 3), shape_j (N, 4), depth_frac (N,))`` in
        [m, rad]; ``depth_frac`` is the penetration along the approach over the smaller semi-minor axis.
    """
    from solver.contact import contact_batch

    rng = np.random.default_rng(seed)
    if mix not in MIXES:
        raise ValueError(f"bench contact mix {mix!r}: expected one of {', '.join(MIXES)}")
    shapes = _shapes if mix == "full" else _shapes_seeds
    fam = np.arange(n_pairs) % 16
    si = shapes(rng, n_pairs, fam % 4)
    sj = shapes(rng, n_pairs, fam // 4)
    pi = np.column_stack([rng.uniform(-0.01, 0.01, (n_pairs, 2)), rng.uniform(-np.pi, np.pi, n_pairs)])
    ang = rng.uniform(-np.pi, np.pi, n_pairs)
    u = np.column_stack([np.cos(ang), np.sin(ang)])
    thj = rng.uniform(-np.pi, np.pi, n_pairs)
    lo = np.zeros(n_pairs)
    hi = np.hypot(si[:, 0], si[:, 1]) + np.hypot(sj[:, 0], sj[:, 1])
    for _ in range(48):  # touching distance along u: bisection on the MTD sign
        mid = 0.5 * (lo + hi)
        pj = np.column_stack([pi[:, :2] + mid[:, None] * u, thj])
        hit = contact_batch(pi, si, pj, sj, method="mtd", tol=1e-12).overlap > 0.0
        lo = np.where(hit, mid, lo)
        hi = np.where(hit, hi, mid)
    size = np.minimum(si[:, 1], sj[:, 1])
    frac = 10.0 ** rng.uniform(-5.0, math.log10(0.2), n_pairs)
    pj = np.column_stack([pi[:, :2] + (lo - frac * size)[:, None] * u, thj])
    return pi, si, pj, sj, frac


def _near_misses(pi, si, pj, sj, frac, rng):
    """pose_j (N, 3) of the same pairs moved out along the centre line to a gap of 1e-3 .. 3e-2 of
    the smaller semi-minor axis (near misses that pass a broad phase's box test)."""
    size = np.minimum(si[:, 1], sj[:, 1])
    d = pj[:, :2] - pi[:, :2]
    dist = np.hypot(d[:, 0], d[:, 1])
    gap = 10.0 ** rng.uniform(-3.0, math.log10(3e-2), len(pi)) * size
    pj_apart = pj.copy()
    pj_apart[:, :2] = pi[:, :2] + ((dist + frac * size + gap) / dist)[:, None] * d
    return pj_apart


#: the four shape families of ``make_pairs`` (pair k has i of family k % 4 and j of family (k // 4) % 4)
FAMILIES = ("disc", "ellipse", "superellipse", "n1 != n2")


def families(n_pairs=20000, seed=0, mix="full", method="intersection", tol=1e-10, repeat=5, max_iter=50):
    """Cold ``method`` timed per shape family of i and j (``FAMILIES``, 16 cells) and over all pairs:
    where the narrow phase spends its time. Rows ``{"i", "j", "n", "ns_per_contact", "ns_per_apart"}``,
    the first with ``i == j == "all"``; each cell's pairs are copied out contiguous and timed as a
    batch, best of ``repeat`` passes (as :func:`run`, the same pairs and near misses)."""
    from solver.contact import METHOD_IDS, METHODS, WARM_SIZE

    if method not in METHOD_IDS:
        raise ValueError(f"method: unknown method {method!r}; expected one of {', '.join(METHODS)}")
    pi, si, pj, sj, frac = make_pairs(n_pairs, seed, mix)
    pj_apart = _near_misses(pi, si, pj, sj, frac, np.random.default_rng(seed + 1))
    fam = np.arange(n_pairs) % 16
    mid = METHOD_IDS[method]
    cells = [("all", "all", np.arange(n_pairs))]
    cells += [(FAMILIES[f % 4], FAMILIES[f // 4], np.flatnonzero(fam == f)) for f in range(16)]
    _time_kernel(pi[:2], si[:2], pj[:2], sj[:2], mid, tol, max_iter, np.zeros((2, WARM_SIZE)), 1)  # compile
    rows = []
    for fi, fj, idx in cells:
        if len(idx) == 0:
            continue
        a, b, c, d, e = (np.ascontiguousarray(x[idx]) for x in (pi, si, pj, sj, pj_apart))
        zeros = np.zeros((len(idx), WARM_SIZE))
        ns = _time_kernel(a, b, c, d, mid, float(tol), max_iter, zeros, repeat)[0]
        ns_a = _time_kernel(a, b, e, d, mid, float(tol), max_iter, zeros, repeat)[0]
        rows.append(dict(i=fi, j=fj, n=int(len(idx)), ns_per_contact=ns, ns_per_apart=ns_a))
    return rows


def _time_kernel(pi, si, pj, sj, mid, tol, max_iter, warm0, repeat):
    from solver.contact import _contact_many

    n = len(pi)
    code = np.zeros(n, dtype=np.int64)
    ov = np.zeros(n)
    nrm = np.zeros((n, 2))
    pt = np.zeros((n, 2))
    best = np.inf
    warm = warm0.copy()
    for _ in range(repeat):
        warm[:] = warm0
        t0 = time.perf_counter()
        _contact_many(pi, si, pj, sj, mid, tol, max_iter, warm, code, ov, nrm, pt)
        best = min(best, time.perf_counter() - t0)
    return best * 1e9 / n, code, ov, nrm, warm


def _errors(code, ov, nrm, ref):
    both = (code >= 1) & (ref.code >= 1)
    rel = np.abs(ov[both] - ref.overlap[both]) / ref.overlap[both]
    cosang = np.clip(np.sum(nrm[both] * ref.normal[both], axis=1), -1.0, 1.0)
    ang = np.degrees(np.arccos(cosang))
    return (float(np.median(rel)) if rel.size else math.nan, float(rel.max()) if rel.size else math.nan,
            float(ang.max()) if ang.size else math.nan)


def _ref_check(pi, si, pj, sj, ref, n_check):
    """Largest relative difference of the chord reference from the dense shapely polygon geometry."""
    try:
        from tests import naive  # the polygon reference lives with the tests
    except ImportError:
        return math.nan
    worst = 0.0
    done = 0
    for k in range(len(pi)):
        if done >= n_check:
            break
        if ref.code[k] != 1 or ref.overlap[k] < 1e-2 * min(si[k, 1], sj[k, 1]):
            continue  # polygon faceting dominates smaller overlaps
        poly = naive.polygon_chord_contact(pi[k], si[k], pj[k], sj[k])
        if poly is None:
            continue
        worst = max(worst, abs(poly["overlap"] - ref.overlap[k]) / ref.overlap[k])
        done += 1
    return worst


def run(methods=None, tols=(1e-6, 1e-8, 1e-10), n_pairs=20000, seed=0, repeat=3, n_check=50, max_iter=50,
        mix="full"):
    """Benchmark rows, one per method and tolerance (see the module docstring for the keys), on the
    pairs of ``mix``."""
    from solver.contact import METHOD_IDS, METHODS, WARM_SIZE, contact_batch

    methods = list(METHODS if methods is None else methods)
    for m in methods:
        if m not in METHOD_IDS:
            raise ValueError(f"methods: unknown method {m!r}; expected one of {', '.join(METHODS)}")
    pi, si, pj, sj, frac = make_pairs(n_pairs, seed, mix)
    rng = np.random.default_rng(seed + 1)
    size = np.minimum(si[:, 1], sj[:, 1])
    # a DEM step moves a contact by a small fraction of its overlap
    move = np.minimum(1e-4, 0.05 * frac) * size
    pj2 = pj.copy()
    pj2[:, :2] += move[:, None] * rng.normal(size=(n_pairs, 2))
    pj2[:, 2] += move / size * rng.normal(size=n_pairs)
    pj_apart = _near_misses(pi, si, pj, sj, frac, rng)
    refs = {}
    for kind in ("intersection", "mtd"):
        refs[kind] = (contact_batch(pi, si, pj, sj, method=kind, tol=REF_TOL),
                      contact_batch(pi, si, pj2, sj, method=kind, tol=REF_TOL))
    check = _ref_check(pi, si, pj, sj, refs["intersection"][0], n_check)
    # compile outside the timings
    contact_batch(pi[:2], si[:2], pj[:2], sj[:2], method=methods[0])
    rows = []
    for m in methods:
        ref, ref2 = refs["mtd" if m == "mtd" else "intersection"]
        mid = METHOD_IDS[m]
        for tol in tols:
            zeros = np.zeros((n_pairs, WARM_SIZE))
            ns, code, ov, nrm, warm = _time_kernel(pi, si, pj, sj, mid, float(tol), max_iter, zeros, repeat)
            med, mx, ang = _errors(code, ov, nrm, ref)
            row = dict(method=m, mix=mix, tol=float(tol), ns_per_contact=ns, ns_per_contact_warm=math.nan,
                       overlap_rel_err_median=med, overlap_rel_err_max=mx, normal_err_deg_max=ang,
                       warm_overlap_rel_err_max=math.nan,
                       failures=int((code == -1).sum()),
                       missed=int(((code == 0) & (ref.code >= 1)).sum()),
                       fallbacks=int((code == 2).sum()), n_pairs=int(n_pairs), ref_check_rel_err_max=check)
            ns_a, code_a, _, _, _ = _time_kernel(pi, si, pj_apart, sj, mid, float(tol), max_iter,
                                                 np.zeros((n_pairs, WARM_SIZE)), repeat)
            row["ns_per_apart"] = ns_a
            row["false_contacts"] = int((code_a != 0).sum())
            if m != "paper":
                ns_w, code_w, ov_w, nrm_w, _ = _time_kernel(pi, si, pj2, sj, mid, float(tol), max_iter, warm,
                                                            repeat)
                row["ns_per_contact_warm"] = ns_w
                row["warm_overlap_rel_err_max"] = _errors(code_w, ov_w, nrm_w, ref2)[1]
                row["failures"] += int((code_w == -1).sum())
            rows.append(row)
    return rows


def engine_warm(n=1000, pre_steps=40000, repeat=20):
    """Warm narrow phase in the engine's setting (module docstring). Returns a dict with
    ``n, pre_steps, pairs, contacts, ns_per_warm_contact, ns_per_apart_pair, cold_fraction``
    (the share of contact pairs the warm start handed to the cold path), ``ns_per_cold_contact``
    (the same contacts from no warm data), ``warm_cold_overlap_rel_diff_max`` and
    ``warm_cold_disagree`` (pairs in contact by one of the two solves only)."""
    from numba import njit

    from seedsim import bench_speed
    from solver.contact import METHOD_IDS, NOT_HANDLED, _pp_contact_cs, _pp_warm
    from solver.engine import simulate

    frames = []
    m = bench_speed.build_model(n, "superellipses", duration_steps=pre_steps)
    res = simulate(m, on_frame=lambda f: frames.__setitem__(slice(None), [f]))
    if res.status != "finished":
        raise RuntimeError(f"bench pre-run failed: {res.message}")
    st = frames[-1].state
    a, b = bench_speed._superellipse_axes()
    dt = bench_speed.DT
    pos = st["live_pos"] + dt * st["live_vel"]
    th = st["live_theta"] + dt * st["live_omega"]
    cs = np.column_stack([np.cos(th), np.sin(th)])
    start = st["nb_start"]
    ii = np.repeat(np.arange(len(start) - 1), np.diff(start))
    jj = np.asarray(st["nb_j"])
    warm0 = np.asarray(st["nb_warm"])
    in_contact = (warm0[:, 2].astype(np.int64) & 4) != 0
    apart = (warm0[:, 2].astype(np.int64) & 8) != 0
    mid = METHOD_IDS["intersection"]

    @njit(cache=False)
    def loop(ii, jj, pos, th, cs, a, b, warm, cold, ov):
        acc = 0.0
        for e in range(ii.size):
            i = ii[e]
            j = jj[e]
            r = _pp_warm(pos[i, 0], pos[i, 1], cs[i, 0], cs[i, 1], a, b, 3.0, 3.0, pos[j, 0], pos[j, 1],
                         cs[j, 0], cs[j, 1], a, b, 3.0, 3.0, mid, 1e-10, 50, warm[e])
            if r[0] == NOT_HANDLED:
                cold[0] += 1
                r = _pp_contact_cs(pos[i, 0], pos[i, 1], th[i], cs[i, 0], cs[i, 1], a, b, 3.0, 3.0,
                                   pos[j, 0], pos[j, 1], th[j], cs[j, 0], cs[j, 1], a, b, 3.0, 3.0, mid,
                                   1e-10, 50, warm[e])
            ov[e] = r[1]
            acc += r[1]
        return acc

    out = {"n": int(n), "pre_steps": int(pre_steps), "pairs": int(len(jj)),
           "contacts": int(in_contact.sum())}
    overlaps = {}
    for key, sel, keep_warm in (("ns_per_warm_contact", in_contact, True),
                                ("ns_per_apart_pair", apart, True),
                                ("ns_per_cold_contact", in_contact, False)):
        cold = np.zeros(1, dtype=np.int64)
        w0 = np.ascontiguousarray(warm0[sel]) if keep_warm else np.zeros((int(sel.sum()), warm0.shape[1]))
        i2, j2 = ii[sel], jj[sel]
        ov = np.zeros(i2.size)
        loop(i2, j2, pos, th, cs, a, b, w0.copy(), cold, ov)
        best = math.inf
        for _ in range(repeat):
            w = w0.copy()
            cold[0] = 0
            t0 = time.perf_counter()
            loop(i2, j2, pos, th, cs, a, b, w, cold, ov)
            best = min(best, time.perf_counter() - t0)
        out[key] = best * 1e9 / max(int(sel.sum()), 1)
        overlaps[key] = ov
        if key == "ns_per_warm_contact":
            out["cold_fraction"] = float(cold[0]) / max(int(sel.sum()), 1)
    w_ov, c_ov = overlaps["ns_per_warm_contact"], overlaps["ns_per_cold_contact"]
    both = (w_ov > 0.0) & (c_ov > 0.0)
    out["warm_cold_overlap_rel_diff_max"] = (float(np.max(np.abs(w_ov[both] - c_ov[both]) / c_ov[both]))
                                             if both.any() else math.nan)
    out["warm_cold_disagree"] = int(((w_ov > 0.0) != (c_ov > 0.0)).sum())  # contact in one only
    return out


def format_table(rows) -> str:
    """Plain-text table of :func:`run` rows."""
    head = (f"{'method':<13}{'tol':>8}{'ns cold':>10}{'ns warm':>10}{'ns apart':>10}{'rel med':>10}"
            f"{'rel max':>10}{'deg max':>10}{'fail':>6}{'miss':>6}{'fallb':>6}{'false':>6}")
    lines = [head]
    for r in rows:
        lines.append(
            f"{r['method']:<13}{r['tol']:>8.0e}{r['ns_per_contact']:>10.0f}{r['ns_per_contact_warm']:>10.0f}"
            f"{r['ns_per_apart']:>10.0f}{r['overlap_rel_err_median']:>10.1e}{r['overlap_rel_err_max']:>10.1e}"
            f"{r['normal_err_deg_max']:>10.1e}{r['failures']:>6d}{r['missed']:>6d}{r['fallbacks']:>6d}"
            f"{r['false_contacts']:>6d}"
        )
    return "\n".join(lines)


def plot(rows, path):
    """Run time (cold and warm) against the maximum relative overlap error, one marker per method.

    Args:
        rows: output of :func:`run`.
        path: image file to write (PNG/SVG by extension).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(6.5, 4.5))
    for m in dict.fromkeys(r["method"] for r in rows):
        sel = [r for r in rows if r["method"] == m]
        err = [max(r["overlap_rel_err_max"], 1e-17) for r in sel]
        (line,) = ax.plot(err, [r["ns_per_contact"] for r in sel], "o-", label=f"{m} cold")
        warm = [r["ns_per_contact_warm"] for r in sel]
        if not all(math.isnan(w) for w in warm):
            ax.plot(err, warm, "s--", color=line.get_color(), label=f"{m} warm")
        for r, e in zip(sel, err):
            ax.annotate(f"{r['tol']:.0e}", (e, r["ns_per_contact"]), fontsize=7, xytext=(3, 3),
                        textcoords="offset points")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("max relative overlap error vs reference")
    ax.set_ylabel("ns per contact (one thread)")
    ax.set_title("particle–particle narrow phase")
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    fig.savefig(path)
    plt.close(fig)
    return path
