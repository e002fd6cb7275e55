"""Acceptance thresholds for seeding-uniformity indices, keyed by standard, with their sources.

Every value carries the source it was taken from and a `verified` flag copied from the project's
research brief (`shared/research/seed-meter-domain.md` §1): True [V] means the value was read in a
public copy of the standard or a page quoting it; False [U] means it is widely quoted but the
clause text was not retrieved. Reports print both, so a designer sees how firm a limit is.

Index keys name entries of the statistics dict (`reports.stats.compute_stats`):
    quality_of_feed_index, multiples_index, miss_index  [%], ISO 7256-1 classes (= GB/T 6973's
        合格指数, 重播指数, 漏播指数);
    precision  [%] Kachman & Smith's s2 / Xr of the single spacings;
    gbt6973.cv_qualified  [%] 合格粒距变异系数, CV of the qualified spacings about their mean;
    flow.cv  [%] CV of the seed flow in time windows (drills).

JB/T 10293 (and GB/T 6973, whose test method it accompanies) has three rows by theoretical
spacing Xr: Xr ≤ 0.10 m, 0.10 < Xr ≤ 0.20 m, Xr > 0.20 m.
"""

from __future__ import annotations

import re
from dataclasses import dataclass

from reports import ReportError

__all__ = [
    "Limit",
    "Band",
    "Standard",
    "STANDARDS",
    "DEFAULT_STANDARD",
    "get_standard",
    "thresholds_for",
    "evaluate",
]


@dataclass(frozen=True)
class Limit:
    """One acceptance limit: `value(index) op limit`, op ">=" or "<=", in percent."""

    index: str
    op: str
    limit: float
    label: str


#: relative tolerance on Xr at a band's edges (`Band.contains`), as stats.BOUNDARY_TOL on x / Xr
BAND_TOL = 1e-9


@dataclass(frozen=True)
class Band:
    """Limits that apply for xr_min < Xr <= xr_max [m] (None: unbounded). An Xr within
    `BAND_TOL` (relative) of an edge is on it: 12.3 km/h over 41 r/min x 25 cells is 20 cm, which
    floating point makes 0.20000000000000004 m."""

    xr_min: float | None
    xr_max: float | None
    limits: tuple[Limit, ...]

    def contains(self, xr: float | None) -> bool:
        if xr is None:
            return self.xr_min is None and self.xr_max is None
        if self.xr_min is not None and not xr > self.xr_min * (1.0 + BAND_TOL):
            return False
        if self.xr_max is not None and not xr <= self.xr_max * (1.0 + BAND_TOL):
            return False
        return True

    def describe(self) -> str:
        if self.xr_min is None and self.xr_max is None:
            return "all Xr"
        if self.xr_min is None:
            return f"Xr ≤ {self.xr_max * 100:g} cm"
        if self.xr_max is None:
            return f"Xr > {self.xr_min * 100:g} cm"
        return f"{self.xr_min * 100:g} cm < Xr ≤ {self.xr_max * 100:g} cm"


@dataclass(frozen=True)
class Standard:
    """A standard's acceptance table. `source` is a citation without web addresses (reports
    must stay free of external references); `url` keeps the address where one was found."""

    name: str
    title: str
    source: str
    verified: bool
    bands: tuple[Band, ...]
    url: str = ""
    aliases: tuple[str, ...] = ()


def _qfi(v):
    return Limit("quality_of_feed_index", ">=", v, "合格指数 / quality of feed index")


def _mult(v):
    return Limit("multiples_index", "<=", v, "重播指数 / multiples index")


def _miss(v):
    return Limit("miss_index", "<=", v, "漏播指数 / miss index")


def _cvq(v):
    return Limit("gbt6973.cv_qualified", "<=", v, "合格粒距变异系数 / CV of qualified spacings")


_JBT_BANDS = (
    Band(None, 0.10, (_qfi(60.0), _mult(30.0), _miss(15.0), _cvq(40.0))),
    Band(0.10, 0.20, (_qfi(75.0), _mult(20.0), _miss(10.0), _cvq(35.0))),
    Band(0.20, None, (_qfi(80.0), _mult(15.0), _miss(8.0), _cvq(30.0))),
)

STANDARDS: dict[str, Standard] = {
    s.name: s
    for s in (
        Standard(
            name="JB/T 10293",
            title="单粒(精密)播种机 技术条件 (single-seed precision drills, specifications)",
            source=(
                "JB/T 10293, rows by theoretical spacing Xr as quoted in Chinese seed-meter "
                "papers; the standard's clause text was not retrieved"
            ),
            verified=False,
            bands=_JBT_BANDS,
        ),
        Standard(
            name="GB/T 6973-2005",
            title="单粒(精密)播种机试验方法 (test methods, MOD ISO 7256-1:1984)",
            source=(
                "GB/T 6973-2005 defines the indices (合格/重播/漏播指数, 合格粒距变异系数); it sets "
                "no acceptance values, so the JB/T 10293 rows by Xr are applied (not verified)"
            ),
            verified=False,
            bands=_JBT_BANDS,
            url="https://std.samr.gov.cn/gb/search/gbDetailed?id=71F772D7B981D3A7E05397BE0A0AB82A",
            aliases=("GB/T 6973",),
        ),
        Standard(
            name="DB32/T 1023-2007",
            title="Jiangsu local standard, maize precision / reduced-rate planters",
            source="DB32/T 1023-2007: 合格指数 ≥ 80 %, 重播 ≤ 8 %, 漏播 ≤ 8 %, 变异系数 ≤ 30 %",
            verified=True,
            bands=(Band(None, None, (_qfi(80.0), _mult(8.0), _miss(8.0), _cvq(30.0))),),
            url="https://my478.com/nongji/201808/5841.html",
            aliases=("DB32/T 1023",),
        ),
        Standard(
            name="NY/T 1628-2008",
            title="玉米免耕播种机 作业质量 (maize no-till planters, precision mode)",
            source="NY/T 1628-2008: 粒距合格率 ≥ 95 %, 重播率 ≤ 2 %, 漏播率 ≤ 2 %",
            verified=True,
            bands=(Band(None, None, (_qfi(95.0), _mult(2.0), _miss(2.0))),),
            url="http://shtianchun.com/220/224/226/2013-06-28/30460.html",
            aliases=("NY/T 1628",),
        ),
        Standard(
            name="Kachman & Smith 1995",
            title="ISO 7256-1 indices; precision limit for precision planters",
            source=(
                "Kachman S.D., Smith J.A. (1995), Alternative measures of accuracy in plant "
                "spacing for planters using single seed metering, Trans. ASAE 38(2):379-387; "
                "'PREC ≤ 29 % acceptable' is widely attributed to it (not verified). ISO "
                "7256-1 itself is a test method and sets no acceptance values"
            ),
            verified=False,
            bands=(Band(None, None, (Limit("precision", "<=", 29.0, "precision C = s2/Xr"),)),),
            aliases=("ISO 7256-1", "K&S", "ISO"),
        ),
        Standard(
            name="DB32/T 1026-2007",
            title="Jiangsu local standard, rapeseed drill (flow metrics for drills)",
            source=(
                "DB32/T 1026-2007: 总排种量稳定性变异系数 ≤ 2.6 % (applied here to the CV of "
                "seeds per time window)"
            ),
            verified=True,
            bands=(Band(None, None, (Limit("flow.cv", "<=", 2.6, "排种量稳定性 / flow CV"),)),),
            aliases=("DB32/T 1026",),
        ),
    )
}

DEFAULT_STANDARD = "JB/T 10293"


def _norm(name: str) -> str:
    return re.sub(r"\s+", "", str(name)).lower()


def _strip_year(name: str) -> str:
    return re.sub(r"\s*[-–]\s*(19|20)\d\d\s*$", "", str(name))


def get_standard(name: str) -> Standard:
    """Look a standard up by name or alias (case and spaces ignored; the year suffix is
    optional both ways: "JB/T 10293-2013" matches "JB/T 10293", "GB/T 6973" matches
    "GB/T 6973-2005").

    Raises:
        ReportError: unknown name (the message lists the known ones).
    """
    table: dict[str, Standard] = {}
    for std in STANDARDS.values():
        for alias in (std.name,) + std.aliases:
            table.setdefault(_norm(alias), std)
            table.setdefault(_norm(_strip_year(alias)), std)
    for key in (_norm(name), _norm(_strip_year(name))):
        if key in table:
            return table[key]
    known = ", ".join(STANDARDS)
    raise ReportError(f"report.standard: unknown standard {name!r} (known: {known})")


def thresholds_for(name: str, xr_m: float | None) -> dict:
    """The limits of standard `name` that apply at theoretical spacing `xr_m` [m].

    Returns:
        dict with standard, title, source, url, verified, band (text, or None when Xr is not
        known and the standard has Xr bands) and limits: list of {index, op, limit, label}.
    """
    std = get_standard(name)
    band = next((b for b in std.bands if b.contains(xr_m)), None)
    return {
        "standard": std.name,
        "title": std.title,
        "source": std.source,
        "url": std.url,
        "verified": std.verified,
        "band": band.describe() if band else None,
        "limits": [
            {"index": lim.index, "op": lim.op, "limit": lim.limit, "label": lim.label}
            for lim in (band.limits if band else ())
        ],
    }


def _lookup(stats: dict, key: str):
    value = stats
    for part in key.split("."):
        if not isinstance(value, dict) or part not in value:
            return None
        value = value[part]
    return value if isinstance(value, (int, float)) else None


def evaluate(stats: dict, thresholds: dict) -> list[dict]:
    """Pass/fail per limit: list of {index, label, value, op, limit, pass}; `pass` is None when
    the index could not be computed, or when the statistics are not meaningful (``status`` other
    than "ok": too few seeds; one spacing of two seeds is not a quality of feed of 100 %)."""
    rows = []
    meaningful = stats.get("status", "ok") == "ok"
    for lim in thresholds.get("limits", []):
        value = _lookup(stats, lim["index"])
        if value is None or not meaningful:
            ok = None
        elif lim["op"] == ">=":
            ok = bool(value >= lim["limit"])
        else:
            ok = bool(value <= lim["limit"])
        rows.append({**lim, "value": value, "pass": ok})
    return rows
