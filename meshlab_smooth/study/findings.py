"""The thesis's qualitative findings, re-checked on the study's numbers.

Claims of "A Comparative Study of Mesh Smoothing Methods with Flipping in 2D and
3D" (ch. 4 and 5) and of the study brief, each turned into a test on the runs of a study:
``holds`` is True / False, or None when the study lacks the inputs or methods the
test needs. ``evidence`` quotes the numbers.

Thesis method names -> engine names (see the report's "Method names"): Smart
Laplacian -> ``smart_laplacian``; ODT -> ``odt``; Aspect ratio -> ``aspect_ratio``;
Average circumcenter -> in 2D ``average_circumcenter`` (the plain mean of the
circumcenters; the area-weighted mean of eq. 2.4, ``cvt``, is the same point as
``odt`` for interior vertices), in 3D ``odt`` (the tet engine's volume-weighted
circumcenter mean, eq. 2.4; the tet engine has no plain mean). In 3D the thesis's
ODT and average circumcenter therefore map to the same method.
"""

from __future__ import annotations

import math

#: thesis method -> engine method, per dimension
THESIS_2D = {"Smart Laplacian": "smart_laplacian", "ODT": "odt", "Aspect ratio": "aspect_ratio",
             "Average circumcenter": "average_circumcenter"}
THESIS_3D = {"Smart Laplacian": "smart_laplacian", "ODT": "odt", "Aspect ratio": "aspect_ratio",
             "Average circumcenter": "odt"}
#: the thesis's Tables 4.1 (2D) and 4.2 (3D): method -> (speed, quality, grading)
TABLE_4_1 = {"Smart Laplacian": ("Good", "Medium", "Good"), "ODT": ("Good", "Good", "Poor"),
             "Aspect ratio": ("Medium", "Good", "Poor"), "Average circumcenter": ("Medium", "Good", "Good")}
TABLE_4_2 = {"Smart Laplacian": ("Good", "Poor", "Poor"), "ODT": ("Medium", "Good", "Poor"),
             "Aspect ratio": ("Medium", "Good", "Poor"), "Average circumcenter": ("Good", "Good", "Good")}


class _Runs:
    def __init__(self, data):
        self.data = data
        self.ok = [r for r in data["runs"] if r["error"] is None]
        self.inputs = {i["name"]: i for i in data["inputs"]}

    def names(self, kind):
        return [i["name"] for i in self.data["inputs"] if i["kind"] == kind]

    def get(self, name, method, mode):
        for r in self.ok:
            if (r["input"], r["method"], r["flip_mode"]) == (name, method, mode):
                return r
        return None

    def mode_runs(self, name, mode):
        return [r for r in self.ok if r["input"] == name and r["flip_mode"] == mode]


def _f(x, d=2):
    return "nan" if x is None or (isinstance(x, float) and math.isnan(x)) else f"{x:.{d}f}"


def _none(claim, source, why):
    return {"claim": claim, "source": source, "holds": None, "evidence": why}


def _flipping_improves(R: _Runs, kind: str) -> dict:
    claim = ("Flipping improves 2D meshes" if kind == "planar"
             else "Flipping improves curved surface meshes too (not in the thesis)")
    source = "thesis sec. 4.1, 5.1" if kind == "planar" else "extension"
    parts, better, total = [], 0, 0
    for name in R.names(kind):
        diffs = []
        for r in R.mode_runs(name, "none"):
            f = R.get(name, r["method"], "flips")
            if f is None:
                continue
            total += 1
            d = f["quality"]["quality_score"] - r["quality"]["quality_score"]
            diffs.append(d)
            better += d > 0
        if diffs:
            parts.append(f"{name}: mean min angle higher with flips for {sum(d > 0 for d in diffs)}/{len(diffs)} "
                         f"methods (mean change {sum(diffs) / len(diffs):+.2f} deg)")
    if not total:
        return _none(claim, source, f"no {kind} input with runs in both modes")
    return {"claim": claim, "source": source, "holds": better == total, "evidence": "; ".join(parts) + "."}


def _best_quality(R: _Runs, kind, mode, mapping, thesis_name, claim, source) -> dict:
    want = mapping[thesis_name]
    parts, holds = [], []
    for name in R.names(kind):
        rs = [r for r in R.mode_runs(name, mode) if r["method"] in mapping.values()]
        if not rs or R.get(name, want, mode) is None:
            continue
        rs.sort(key=lambda r: -r["quality"]["quality_score"])
        best = rs[0]["quality"]["quality_score"]
        holds.append(R.get(name, want, mode)["quality"]["quality_score"] >= best - 1e-9)
        parts.append(f"{name}: " + ", ".join(f"{r['method']} {_f(r['quality']['quality_score'])}" for r in rs[:4]))
    if not holds:
        return _none(claim, source, f"needs a {kind} input and the methods {sorted(set(mapping.values()))}")
    return {"claim": claim, "source": source, "holds": all(holds),
            "evidence": "mean min angle of the thesis's methods, best first: " + "; ".join(parts) + "."}


def _odt_without_flips(R: _Runs) -> dict:
    claim = ("Without flipping, smart Laplacian and average circumcenter improve 2D quality more than ODT")
    source = "thesis sec. 4.1, Figure 4.1"
    parts, holds = [], []
    for name in R.names("planar"):
        sl, ac, odt = (R.get(name, m, "none") for m in ("smart_laplacian", "average_circumcenter", "odt"))
        if None in (sl, ac, odt):
            continue
        q = [x["quality"]["quality_score"] for x in (sl, ac, odt)]
        holds.append(q[2] < q[0] and q[2] < q[1])
        parts.append(f"{name} (without flips) mean min angle: smart_laplacian {_f(q[0])}, average_circumcenter "
                     f"{_f(q[1])}, odt {_f(q[2])}; radius ratio > 2: " + ", ".join(
                         f"{x['method']} {x['quality']['radius_ratio_gt_2']}" for x in (sl, ac, odt)))
    if not holds:
        return _none(claim, source, "needs a planar input with smart_laplacian, average_circumcenter and odt")
    return {"claim": claim, "source": source, "holds": all(holds), "evidence": "; ".join(parts) + "."}


def _pairwise_slivers_3d(R: _Runs, better: str, worse: str, modes, claim: str, source: str) -> dict:
    """``better`` leaves fewer slivers than ``worse`` in each of ``modes`` on every tet input."""
    parts, holds = [], []
    for name in R.names("tet"):
        for mode in modes:
            a, b = R.get(name, better, mode), R.get(name, worse, mode)
            if a is None or b is None:
                continue
            holds.append(a["quality"]["slivers"] < b["quality"]["slivers"])
            parts.append(f"{name} {mode}: {better} {a['quality']['slivers']}, {worse} {b['quality']['slivers']}")
    if not holds:
        return _none(claim, source, f"needs a tet input with {better} and {worse}")
    return {"claim": claim, "source": source, "holds": all(holds), "evidence": "slivers: " + "; ".join(parts) + "."}


def _most_slivers_naive(R: _Runs, method: str, claim: str, source: str) -> dict:
    parts, holds = [], []
    for name in R.names("tet"):
        rs = [r for r in R.mode_runs(name, "naive") if r["method"] in THESIS_3D.values()]
        m = R.get(name, method, "naive")
        if m is None or len(rs) < 2:
            continue
        holds.append(m["quality"]["slivers"] == max(r["quality"]["slivers"] for r in rs))
        parts.append(f"{name}: " + ", ".join(f"{r['method']} {r['quality']['slivers']}" for r in rs))
    if not holds:
        return _none(claim, source, f"needs a tet input with {method} and another thesis method")
    return {"claim": claim, "source": source, "holds": all(holds),
            "evidence": "slivers with naive flipping: " + "; ".join(parts) + "."}


def _solid_angle_share(R: _Runs, mode: str) -> dict:
    claim = (f"Smoothing {'with guarded flipping' if mode == 'guarded' else 'without flipping'} lowers the share "
             "of tets below the solid-angle paper's conjectured solid-angle bound 0.175*pi/3 sr")
    source = "\"On Measuring the Quality of 3-D Triangulation\", conclusion"
    parts, outcomes = [], []
    for name in R.names("tet"):
        orig = R.inputs[name]["original"]["share_below_solid_angle_bound"]
        rs = R.mode_runs(name, mode)
        if not rs:
            continue
        ok = [r["quality"]["share_below_solid_angle_bound"] < orig for r in rs]
        outcomes.append(ok)
        parts.append(f"{name}: original {100 * orig:.2f}%; " + ", ".join(
            f"{r['method']} {100 * r['quality']['share_below_solid_angle_bound']:.2f}%" for r in rs)
            + f" ({sum(ok)}/{len(ok)} methods)")
    if not outcomes:
        return _none(claim, source, f"no tet input with runs {mode}")
    return {"claim": claim, "source": source, "holds": all(sum(o) * 2 > len(o) for o in outcomes),
            "evidence": "share of tets below the bound: " + "; ".join(parts)
                        + ". Holds when a majority of methods pass on every tet input."}


def _slowest(R: _Runs) -> dict:
    claim, source = "ODT is the slowest 2D method, taking the most sweeps to converge", "thesis sec. 5.1"
    parts, holds = [], []
    for name in R.names("planar"):
        rs = [r for r in R.mode_runs(name, "flips") if r["method"] in THESIS_2D.values()]
        odt = R.get(name, "odt", "flips")
        if odt is None or len(rs) < 2:
            continue
        most = max(r["speed"]["iterations"] for r in rs)
        holds.append(odt["speed"]["iterations"] == most)
        parts.append(f"{name} (with flips): " + ", ".join(
            f"{r['method']} {r['speed']['iterations']} sweeps{'' if r['speed']['converged'] else ' (not converged)'}"
            for r in rs))
    if not holds:
        return _none(claim, source, "needs a planar input with odt and another thesis method")
    return {"claim": claim, "source": source, "holds": all(holds), "evidence": "; ".join(parts) + "."}


def _grading_2d(R: _Runs) -> dict:
    claim = "Average circumcenter keeps the grading in 2D, ODT and aspect ratio do not"
    source = "thesis Table 4.1, sec. 5.1"
    parts, holds = [], []
    for name in R.names("planar"):
        ac, odt, ar = (R.get(name, m, "flips") for m in ("average_circumcenter", "odt", "aspect_ratio"))
        if None in (ac, odt, ar):
            continue
        g = [x["grading"]["score"] for x in (ac, odt, ar)]
        holds.append(g[0] > g[1] and g[0] > g[2])
        parts.append(f"{name} (with flips) grading score: average_circumcenter {_f(g[0], 3)}, odt {_f(g[1], 3)}, "
                     f"aspect_ratio {_f(g[2], 3)}")
    if not holds:
        return _none(claim, source, "needs a planar input with average_circumcenter, odt and aspect_ratio")
    return {"claim": claim, "source": source, "holds": all(holds), "evidence": "; ".join(parts) + "."}


def _slivers(R: _Runs, mode: str, claim: str, source: str, test, methods=None, key="slivers",
             lowering: bool = False) -> dict:
    """Sliver test per run; holds when a majority of methods pass on every tet input
    (every one of ``methods`` when given). ``key``: "slivers" or "slivers_interior".
    ``lowering``: a claim that counts go down, not testable on inputs without slivers."""
    parts, outcomes = [], []
    for name in R.names("tet"):
        orig = R.inputs[name]["original"][key]
        rs = [r for r in R.mode_runs(name, mode) if methods is None or r["method"] in methods]
        if not rs:
            continue
        if lowering and orig == 0:
            parts.append(f"{name}: no slivers to lower (not counted)")
            continue
        ok = [test(r["quality"][key], orig, R, name, r["method"]) for r in rs]
        outcomes.append(ok)
        parts.append(f"{name}: original {orig}; " + ", ".join(f"{r['method']} {r['quality'][key]}" for r in rs)
                     + f" ({sum(ok)}/{len(ok)} methods)")
    if not outcomes:
        return _none(claim, source, f"no tet input with slivers and runs {mode}")
    rule = (all(all(o) for o in outcomes) if methods is not None
            else all(sum(o) * 2 > len(o) for o in outcomes))
    return {"claim": claim, "source": source, "holds": rule,
            "evidence": ("slivers with an interior vertex " if key == "slivers_interior" else "slivers ") + {"none": "without flipping", "naive": "with naive flipping",
                                      "guarded": "with guarded flipping"}[mode] + ": " + "; ".join(parts)
                        + (". Holds when every one of these methods passes." if methods is not None
                           else ". Holds when a majority of methods pass on every tet input.")}


def _fewest_slivers_3d(R: _Runs) -> dict:
    claim = "Average circumcenter (3D: odt, eq. 2.4) gives the fewest slivers, with and without flipping"
    source = "thesis Tables 4.3, 4.4, sec. 4.3"
    parts, holds = [], []
    for name in R.names("tet"):
        for mode in ("none", "naive"):
            rs = [r for r in R.mode_runs(name, mode) if r["method"] in THESIS_3D.values()]
            if R.get(name, "odt", mode) is None or len(rs) < 2:
                continue
            least = min(r["quality"]["slivers"] for r in rs)
            holds.append(R.get(name, "odt", mode)["quality"]["slivers"] == least)
            parts.append(f"{name} {mode}: " + ", ".join(f"{r['method']} {r['quality']['slivers']}" for r in rs))
    if not holds:
        return _none(claim, source, "needs a tet input with odt and another thesis method")
    return {"claim": claim, "source": source, "holds": all(holds),
            "evidence": "slivers of the thesis's methods: " + "; ".join(parts) + "."}


def _laplacian_3d(R: _Runs) -> dict:
    claim = "Smart Laplacian has the worst quality in 3D"
    source = "thesis sec. 4.2, Table 4.2"
    parts, holds = [], []
    for name in R.names("tet"):
        for mode in ("none", "naive"):
            rs = [r for r in R.mode_runs(name, mode) if r["method"] in THESIS_3D.values()]
            sl = R.get(name, "smart_laplacian", mode)
            if sl is None or len(rs) < 2:
                continue
            worst = min(r["quality"]["quality_score"] for r in rs)
            holds.append(sl["quality"]["quality_score"] <= worst + 1e-9)
            parts.append(f"{name} {mode}: " + ", ".join(
                f"{r['method']} {_f(r['quality']['quality_score'])}" for r in rs))
    if not holds:
        return _none(claim, source, "needs a tet input with smart_laplacian and another thesis method")
    return {"claim": claim, "source": source, "holds": all(holds),
            "evidence": "mean min dihedral angle (deg): " + "; ".join(parts) + "."}


def _label_agreement(R: _Runs, kind: str) -> dict:
    table, mapping, mode = ((TABLE_4_1, THESIS_2D, "flips") if kind == "planar" else (TABLE_4_2, THESIS_3D, "naive"))
    claim = f"Speed / Quality / Grading labels of thesis Table {'4.1' if kind == 'planar' else '4.2'}"
    source = f"thesis Table {'4.1' if kind == 'planar' else '4.2'}"
    agree = total = 0
    parts = []
    for name in R.names(kind):
        cells = []
        for thesis_name, labels in table.items():
            r = R.get(name, mapping[thesis_name], mode)
            if r is None or "labels" not in r:
                continue
            ours = (r["labels"]["speed"], r["labels"]["quality"], r["labels"]["grading"])
            agree += sum(a == b for a, b in zip(ours, labels))
            total += 3
            cells.append(f"{thesis_name} ({mapping[thesis_name]}) thesis {'/'.join(labels)}, ours {'/'.join(ours)}")
        if cells:
            parts.append(f"{name} ({mode}): " + "; ".join(cells))
    if not total:
        return _none(claim, source, f"needs a {kind} input with the thesis's methods")
    return {"claim": claim + f" agree with ours in {agree} of {total} cells", "source": source,
            "holds": agree * 2 > total,
            "evidence": "; ".join(parts) + ". Labels are relative to all runs of the input (both flip modes); "
                        "holds when more than half the cells agree."}


def check_findings(data: dict) -> list[dict]:
    """Evaluate every finding on the study data (module docstring); a list of
    ``{claim, source, holds, evidence}``."""
    R = _Runs(data)
    return [
        _flipping_improves(R, "planar"),
        _odt_without_flips(R),
        _best_quality(R, "planar", "flips", THESIS_2D, "ODT", "ODT gives the best 2D quality with flipping",
                      "thesis sec. 4.1, 5.3"),
        _slowest(R),
        _grading_2d(R),
        _label_agreement(R, "planar"),
        _flipping_improves(R, "surface"),
        _slivers(R, "none", "Smoothing without flipping lowers the sliver count", "thesis Table 4.3",
                 lambda s, o, *_: s < o, lowering=True),
        _slivers(R, "none", "Smoothing without flipping lowers the count of slivers it can reach "
                 "(those with an interior vertex)", "thesis Table 4.3, restricted to movable slivers",
                 lambda s, o, *_: s < o, key="slivers_interior", lowering=True),
        _slivers(R, "naive", "Naive immediate flipping in 3D multiplies slivers", "thesis Table 4.4, sec. 5.2",
                 lambda s, o, *_: s > o),
        _slivers(R, "guarded", "Guarded flipping lowers the sliver count (below the input and below naive flipping)",
                 "thesis sec. 5.2 asks for this check",
                 lambda s, o, R_, name, m: s < o and (R_.get(name, m, "naive") is None
                                                       or s < R_.get(name, m, "naive")["quality"]["slivers"]),
                 lowering=True),
        _slivers(R, "naive", "ODT and aspect ratio with naive flipping raise the sliver count",
                 "thesis sec. 4.2, Table 4.4",
                 lambda s, o, *_: s > o, methods=("odt", "aspect_ratio")),
        _fewest_slivers_3d(R),
        _pairwise_slivers_3d(R, "aspect_ratio", "odt", ("none", "naive"),
                             "Aspect ratio smoothing leaves fewer slivers than ODT, with and without flipping",
                             "thesis sec. 4.3, Tables 4.3, 4.4"),
        _most_slivers_naive(R, "smart_laplacian", "Smart Laplacian with naive flipping leaves the most slivers",
                            "thesis Table 4.4 (liver, hand)"),
        _laplacian_3d(R),
        _solid_angle_share(R, "none"),
        _solid_angle_share(R, "guarded"),
        _label_agreement(R, "tet"),
    ]
