"""``report.md`` and ``results.json`` of a study: tables shaped like the thesis's Tables 4.1-4.4.

"A Comparative Study of Mesh Smoothing Methods with Flipping in 2D and 3D", ch. 4:
Table 4.1 / 4.2 rate each method's speed, quality and grading (here: the number
and its Good / Medium / Poor label, :mod:`meshlab_smooth.study.labels`), Tables
4.3 / 4.4 count slivers (radius ratio > 10) per model without and with flipping.
The thesis's "ease of implementation" column is not a property of a run and is
left out.

Every table is first built as a spec (:func:`build_tables`): each cell is either a
row-label text or a reference into the study data (``["runs", 3, "quality",
"angle_mean"]``) with its number format. The markdown is rendered from the specs
and the specs are stored in results.json, so every number in report.md can be
traced to (and checked against) the run it came from.
"""

from __future__ import annotations

import json
import math
from pathlib import Path

from meshlab_smooth.errors import MeshInputError
from meshlab_smooth.quality.summary import to_json_safe
from meshlab_smooth.study.labels import GOOD_AT, MEDIUM_AT
from meshlab_smooth.study.measures import BAD_TRIANGLE_RADIUS_RATIO
from meshlab_smooth.study.runners import FLIP_MODES

#: how each flip mode is named in titles
FLIP_TITLES = {"none": "without flipping", "flips": "with flipping", "naive": "with naive (immediate) flipping",
               "guarded": "with guarded flipping"}


def resolve(data: dict, ref):
    """The value at ``ref`` (a list of keys / indices) in ``data``."""
    v = data
    for k in ref:
        v = v[k]
    return v


def format_value(value, decimals: int | None = None, scale: float = 1.0, sig: int | None = None) -> str:
    """How a table cell shows a value: ints as is, floats with ``decimals`` (after ``scale``) or
    ``sig`` significant digits, booleans yes / no, inf / nan spelled out, strings as they are."""
    if value is None:
        return "n/a"
    if isinstance(value, bool):
        return "yes" if value else "no"
    if isinstance(value, int):
        return str(value)
    if isinstance(value, float):
        if math.isnan(value):
            return "nan"
        if math.isinf(value):
            return "inf" if value > 0 else "-inf"
        if sig is not None:
            return f"{value * scale:.{sig}g}"
        return f"{value * scale:.{3 if decimals is None else decimals}f}"
    return str(value)


#: significant digits of values that span orders of magnitude (tiny angles of slivers)
SIG = "sig3"


def _ref(*path, d=None, scale=1.0) -> dict:
    if d == SIG:
        return {"ref": list(path), "decimals": None, "scale": scale, "sig": 3}
    return {"ref": list(path), "decimals": d, "scale": scale}


def _text(s: str) -> dict:
    return {"text": s}


def _run_rows(data, name, cols):
    """Rows ``method | flipping | cols...`` for the runs of input ``name``, method-major order."""
    rows = []
    for r in data["runs"]:
        if r["input"] != name:
            continue
        lead = [_ref("runs", r["id"], "method"), _ref("runs", r["id"], "flip_mode")]
        if r["error"] is not None:
            rows.append(lead + [_text("failed")] * len(cols))
        else:
            rows.append(lead + [_ref("runs", r["id"], *c[0], d=c[1], scale=c[2] if len(c) > 2 else 1.0)
                                for c in cols])
    return rows


def _original_row(i, cols):
    return [_text("original"), _text("-")] + [_ref("inputs", i, "original", c[0][-1], d=c[1],
                                                   scale=c[2] if len(c) > 2 else 1.0) for c in cols]


def build_tables(data: dict) -> list[dict]:
    """Table specs (module docstring) for every input, and the sliver tables over the tet inputs."""
    tables = []
    for i, inp in enumerate(data["inputs"]):
        name, kind = inp["name"], inp["kind"]
        tet = kind == "tet"
        ang = "min dihedral" if tet else "min angle"
        cmp_cols = [(("speed", "seconds"), 3), (("labels", "speed"), None),
                    (("quality", "quality_score"), 2), (("labels", "quality"), None),
                    (("grading", "score"), 3), (("labels", "grading"), None)]
        tables.append({
            "id": f"{name}-comparison", "input": name,
            "title": f"{name}: comparison of smoothing methods (cf. thesis Table {'4.2' if tet else '4.1'})",
            "header": ["method", "flipping", "seconds", "Speed", f"mean {ang} (deg)", "Quality",
                       "grading score", "Grading"],
            "rows": _run_rows(data, name, cmp_cols)})
        sp_cols = [(("speed", "seconds"), 3), (("speed", "iterations"), None), (("speed", "converged"), None),
                   (("speed", "moves"), None), (("speed", "flips"), None)]
        tables.append({
            "id": f"{name}-speed", "input": name, "title": f"{name}: speed",
            "header": ["method", "flipping", "seconds", "sweeps", "converged", "moves", "flips"],
            "rows": _run_rows(data, name, sp_cols)})
        if tet:
            q_cols = [(("quality", "elements"), None), (("quality", "angle_min"), SIG), (("quality", "angle_p5"), 2),
                      (("quality", "angle_mean"), 2), (("quality", "angle_lt_10"), None),
                      (("quality", "radius_ratio_p50"), 3), (("quality", "slivers"), None),
                      (("quality", "slivers_interior"), None),
                      (("quality", "bad_elements"), None), (("quality", "inverted"), None)]
            q_head = ["tets", "min dihedral", "p5", "mean", "< 10 deg", "radius ratio p50",
                      "slivers (> 10)", "slivers with an interior vertex",
                      f"radius ratio >= {BAD_TRIANGLE_RADIUS_RATIO:g}", "inverted"]
        else:
            q_cols = [(("quality", "elements"), None), (("quality", "angle_min"), 2), (("quality", "angle_p5"), 2),
                      (("quality", "angle_mean"), 2), (("quality", "angle_lt_30"), None),
                      (("quality", "radius_ratio_p50"), 3), (("quality", "radius_ratio_max"), 3),
                      (("quality", "radius_ratio_gt_2"), None), (("quality", "bad_elements"), None)]
            q_head = ["triangles", "min angle", "p5", "mean", "< 30 deg", "radius ratio p50", "radius ratio max",
                      "radius ratio > 2", f"radius ratio >= {BAD_TRIANGLE_RADIUS_RATIO:g}"]
        tables.append({
            "id": f"{name}-quality", "input": name, "title": f"{name}: quality ({ang} angles in degrees; radius ratio {'R/3r' if tet else 'R/2r'})",
            "header": ["method", "flipping"] + q_head,
            "rows": [_original_row(i, q_cols)] + _run_rows(data, name, q_cols)})
        if tet:
            s_cols = [(("quality", "min_solid_angle_normalized"), SIG),
                      (("quality", "share_below_solid_angle_bound"), 2, 100.0)]
            tables.append({
                "id": f"{name}-solid-angle", "input": name,
                "title": f"{name}: the solid-angle paper's solid-angle view",
                "header": ["method", "flipping", "min normalized solid angle", "% of tets below 0.175*pi/3 sr"],
                "rows": [_original_row(i, s_cols)] + _run_rows(data, name, s_cols)})
        g_cols = [(("grading", "correlation"), 3), (("grading", "cv_before"), 3), (("grading", "cv_after"), 3),
                  (("grading", "cv_ratio"), 3), (("grading", "score"), 3)]
        tables.append({
            "id": f"{name}-grading", "input": name, "title": f"{name}: grading (local size field kept?)",
            "header": ["method", "flipping", "correlation", "CV before", "CV after", "CV ratio", "score"],
            "rows": _run_rows(data, name, g_cols)})
    tet_inputs = [(i, inp["name"]) for i, inp in enumerate(data["inputs"]) if inp["kind"] == "tet"]
    if tet_inputs:
        methods = list(dict.fromkeys(r["method"] for r in data["runs"] if r["kind"] == "tet"))
        for mode, thesis in (("none", " (cf. thesis Table 4.3)"), ("naive", " (cf. thesis Table 4.4)"),
                             ("guarded", "")):
            rows = [[_text("Original")] + [_ref("inputs", i, "original", "slivers") for i, _ in tet_inputs]]
            for m in methods:
                row = [_text(m)]
                for _, name in tet_inputs:
                    hit = [r for r in data["runs"] if (r["input"], r["method"], r["flip_mode"]) == (name, m, mode)]
                    if not hit:
                        row.append(_text("-"))
                    elif hit[0]["error"] is not None:
                        row.append(_text("failed"))
                    else:
                        row.append(_ref("runs", hit[0]["id"], "quality", "slivers"))
                rows.append(row)
            tables.append({
                "id": f"slivers-{mode}", "input": None,
                "title": f"Sliver count (radius ratio > 10) {FLIP_TITLES[mode]}{thesis}",
                "header": ["smoothing method"] + [n for _, n in tet_inputs], "rows": rows})
    return tables


def render_table(data: dict, table: dict) -> str:
    """Markdown of one table spec."""
    lines = ["| " + " | ".join(table["header"]) + " |", "|" + "---|" * len(table["header"])]
    for row in table["rows"]:
        cells = []
        for c in row:
            if "text" in c:
                cells.append(c["text"])
            else:
                cells.append(format_value(resolve(data, c["ref"]), c["decimals"], c["scale"], c.get("sig")))
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines)


_DEFINITIONS = f"""\
* **Runs.** Every method of each engine on every input, without and with immediate Delaunay
  flipping (thesis Algorithm 1); tet meshes also with *naive* flipping (the thesis's: every move
  that inverts no tet is kept and every non-Delaunay face flipped) and *guarded* flipping (the
  package default: moves and flips that would add slivers are refused). Boundary vertices stay
  fixed, as in the thesis (ch. 4).
* **Speed.** `seconds`: the smoother's own time (tets: summed over one-sweep calls); `sweeps`: sweeps
  run (until converged or the budget); `converged`: the largest move of a sweep fell below the
  tolerance times the input's mean edge length (and, for triangles, no edge flipped), or no vertex
  moved; `moves`: accepted vertex moves; `flips`: edge / face flips done.
* **Quality.** Triangles: Verdict min angle and radius ratio R/2r (the thesis calls radius ratio >= {BAD_TRIANGLE_RADIUS_RATIO:g}
  bad). Tets: min dihedral angle, radius ratio R/3r, slivers = radius ratio > 10 (thesis sec. 4.3; "with an
  interior vertex": those smoothing can move, the others have all four vertices on the fixed boundary),
  the solid-angle paper's smallest solid angle divided by the regular tet's (0.5513 sr) and the share of tets below its
  conjectured bound 0.175*pi/3 sr. The Quality score is the mean over elements of the min angle
  (triangles) or min dihedral angle (tets).
* **Grading.** h_i = mean length of the edges at vertex i, before (h0) and after (h1);
  `correlation` = Pearson r(h0, h1); CV = std/mean; `CV ratio` = CV(h1)/CV(h0) (< 1: the mesh became
  more uniform); `score` = r * min(CV ratio, 1/CV ratio), 1 = size field kept in pattern and spread.
* **Labels** (per input, over all its runs): t = (score - worst) / (best - worst); Good if
  t >= {GOOD_AT:.3f}, Medium if t >= {MEDIUM_AT:.3f}, else Poor (all Good if every run scores the same). Speed
  scores are log(seconds) (lower is better), so Speed labels can change between runs of the same seed; every
  other number is deterministic for a seed.
* **Method names.** Triangle engine (`meshlab_smooth.smoothing`): `cvt` is the thesis's eq. 2.4 (area-weighted
  centroid of circumcenters), `average_circumcenter` the plain mean of circumcenters. Tet engine
  (`meshlab_smooth.tet.improve`): `odt` is the volume-weighted centroid of circumcenters (= eq. 2.4 in 3D),
  `cvt` the centroid of the dual Voronoi cell; there is no separate 3D `average_circumcenter`.
"""


def _json_safe(obj):
    return to_json_safe(obj)


def write_report(out_dir, data: dict) -> tuple[Path, Path]:
    """Write ``report.md`` and ``results.json`` into ``out_dir``; returns their paths."""
    out = Path(out_dir)
    s = data["settings"]
    lines = ["# Smoothing comparison study", "",
             "Re-run of the experiments of \"A Comparative Study of Mesh Smoothing Methods with Flipping in 2D "
             "and 3D\" (ch. 4) by `meshlab_smooth.study`.", "",
             f"Command: `{s['command']}`", "",
             f"Seed {s['seed']}; sweep budget {', '.join(f'{k} {v}' for k, v in s['iterations'].items())}; "
             f"tolerance {s['tolerance']:g}.", "",
             "## Definitions", "", _DEFINITIONS, "## Inputs", "",
             "| input | kind | vertices | elements | movable vertices | source |", "|---|---|---|---|---|---|"]
    for inp in data["inputs"]:
        lines.append(f"| {inp['name']} | {inp['kind']} | {inp['vertices']} | {inp['elements']} | "
                     f"{inp['movable_vertices']} | {inp['source']} |")
    lines.append("")
    by_input: dict = {}
    for t in data["tables"]:
        by_input.setdefault(t["input"], []).append(t)
    figures = data.get("figures", [])
    for inp in data["inputs"]:
        lines += [f"## {inp['name']} ({inp['kind']})", ""]
        for t in by_input.get(inp["name"], []):
            lines += [f"### {t['title']}", "", render_table(data, t), ""]
        for mode in FLIP_MODES[inp["kind"]]:
            fig = f"fig_{inp['name']}_{mode}.png"
            if fig in figures:
                lines += [f"![{inp['name']} {FLIP_TITLES[mode]}]({fig})", "",
                          f"*{inp['name']}, smoothing {FLIP_TITLES[mode]} (cf. thesis Figures 4.1-4.4): "
                          "snapshot coloured by min (dihedral) angle, min angle and radius ratio histograms; "
                          "first row the input.*", ""]
    if by_input.get(None):
        lines += ["## Slivers over the tet meshes (cf. thesis Tables 4.3 and 4.4)", ""]
        for t in by_input[None]:
            lines += [f"### {t['title']}", "", render_table(data, t), ""]
    lines += ["## Thesis findings re-checked", ""]
    for f in data.get("findings", []):
        verdict = {True: "holds", False: "does not hold", None: "not tested"}[f["holds"]]
        lines.append(f"* **{f['claim']}** ({f['source']}): {verdict}. {f['evidence']}")
    failed = [r for r in data["runs"] if r["error"] is not None]
    if failed:
        lines += ["", "## Failed runs", ""]
        lines += [f"* {r['input']} / {r['method']} / {r['flip_mode']}: {r['error']}" for r in failed]
    report = out / "report.md"
    results = out / "results.json"
    try:
        report.write_text("\n".join(lines) + "\n", encoding="utf-8")
        results.write_text(json.dumps(_json_safe(data), indent=1, allow_nan=False) + "\n", encoding="utf-8")
    except OSError as exc:
        raise MeshInputError(f"{out}: cannot write the report: {exc}") from None
    return report, results
