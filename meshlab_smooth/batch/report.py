"""Per-mesh results of a batch and the ``summary.csv`` / ``summary.json`` files.

Each input gets a row: its status (``ok``, ``failed``, ``skipped``, or
``interrupted`` for meshes a Ctrl-C stopped), the error message on one line,
the seconds its worker spent, and the triangle quality before and after the
script. The quality columns are the statistics the reference thesis (T. Prasad,
"Quality-driven smoothing and flipping", sec. 2.3 and ch. 4) reads off its
distributions: smallest angle (min, 1st percentile, median, share of triangles
under 30 degrees) and radius ratio R/(2r) (max, 99th percentile, triangles
over 5), with the face / vertex / degenerate / non-manifold counts; the JSON
file holds the full :func:`~meshlab_smooth.quality.summary.triangle_quality_summary`.

Both files are written atomically (temporary file in the same folder, then
``os.replace``).
"""

from __future__ import annotations

import csv
import io
import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable

from ..quality.summary import to_json_safe

STATUSES = ("ok", "failed", "skipped", "interrupted")
SUMMARY_CSV = "summary.csv"
SUMMARY_JSON = "summary.json"


def _metric(name: str, stat: str) -> Callable[[dict], Any]:
    return lambda s: (s.get("metrics", {}).get(name) or {}).get(stat)


def _share_under_30(s: dict) -> float | None:
    faces = s.get("faces")
    count = s.get("min_angle_lt_30")
    return None if not faces or count is None else count / faces


#: flat quality columns: name -> how to read it from a quality summary dict
QUALITY_COLUMNS: dict[str, Callable[[dict], Any]] = {
    "vertices": lambda s: s.get("vertices"),
    "faces": lambda s: s.get("faces"),
    "degenerate_faces": lambda s: s.get("degenerate_faces"),
    "nonmanifold_edges": lambda s: s.get("nonmanifold_edges"),
    "folded_faces": lambda s: s.get("folded_faces"),
    "min_angle_min": _metric("min_angle", "min"),
    "min_angle_p1": _metric("min_angle", "p1"),
    "min_angle_p50": _metric("min_angle", "p50"),
    "share_min_angle_lt_30": _share_under_30,
    "radius_ratio_p99": _metric("radius_ratio", "p99"),
    "radius_ratio_max": _metric("radius_ratio", "max"),
    "radius_ratio_gt_5": lambda s: s.get("radius_ratio_gt_5"),
}

CSV_COLUMNS = (["input", "output", "status", "error", "seconds"]
               + [f"before_{c}" for c in QUALITY_COLUMNS] + [f"after_{c}" for c in QUALITY_COLUMNS])


@dataclass
class MeshResult:
    """What happened to one input."""

    input: str  #: input path
    output: str  #: output path (written only when status is "ok")
    status: str  #: "ok", "failed", "skipped" or "interrupted"
    error: str = ""  #: one-line message when failed
    seconds: float = 0.0  #: worker time for this mesh (0 when skipped)
    before: dict | None = None  #: quality summary of the input (None when not computed)
    after: dict | None = None  #: quality summary of the output (None when not computed)

    def flat(self) -> dict[str, Any]:
        """The CSV row: identification, status and the flat quality columns."""
        row: dict[str, Any] = {"input": self.input, "output": self.output, "status": self.status,
                               "error": self.error, "seconds": round(self.seconds, 4)}
        for prefix, summary in (("before", self.before), ("after", self.after)):
            for name, read in QUALITY_COLUMNS.items():
                row[f"{prefix}_{name}"] = read(summary) if summary else None
        return row

    def to_json(self) -> dict[str, Any]:
        """The summary.json entry: the flat row plus the full before/after summaries."""
        entry = to_json_safe(self.flat())
        entry["before"] = to_json_safe(self.before)
        entry["after"] = to_json_safe(self.after)
        return entry


@dataclass
class BatchReport:
    """Results of :func:`~meshlab_smooth.batch.run_batch`, one per input, in input order."""

    results: list[MeshResult]
    out_dir: Path
    script: Path
    engine: str  #: where it ran, e.g. "local: 2 worker processes" or "dask: tcp://..."
    seconds: float = 0.0  #: wall time of the whole batch
    summary_csv: Path | None = None
    summary_json: Path | None = None
    counts: dict[str, int] = field(default_factory=dict)

    def __post_init__(self) -> None:
        self.recount()

    def recount(self) -> None:
        self.counts = {s: sum(r.status == s for r in self.results) for s in STATUSES}

    @property
    def failed(self) -> list[MeshResult]:
        return [r for r in self.results if r.status == "failed"]

    @property
    def exit_code(self) -> int:
        """0 if every mesh is ok or skipped, 1 if some failed (or were interrupted)."""
        return 0 if self.counts["failed"] == 0 and self.counts["interrupted"] == 0 else 1

    def line(self) -> str:
        """One-line account, e.g. ``12 meshes: 9 ok, 2 skipped, 1 failed in 3.1 s``."""
        parts = [f"{self.counts[s]} {s}" for s in STATUSES if self.counts[s] or s == "ok"]
        return f"{len(self.results)} meshes: {', '.join(parts)} in {self.seconds:.1f} s ({self.engine})"


def _csv_value(value: Any) -> Any:
    if value is None:
        return ""
    if isinstance(value, float) and not math.isfinite(value):
        return str(value)
    return value


def _write_atomically(path: Path, text: str) -> None:
    tmp = path.with_name(f".{path.name}.{os.getpid()}.tmp")
    try:
        tmp.write_text(text, encoding="utf-8")
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def write_summaries(report: BatchReport) -> None:
    """Write ``summary.csv`` and ``summary.json`` into the report's output folder."""
    report.recount()
    buf = io.StringIO()
    writer = csv.DictWriter(buf, fieldnames=CSV_COLUMNS, lineterminator="\n")
    writer.writeheader()
    for r in report.results:
        writer.writerow({k: _csv_value(v) for k, v in r.flat().items()})
    report.summary_csv = report.out_dir / SUMMARY_CSV
    _write_atomically(report.summary_csv, buf.getvalue())
    data = {
        "script": str(report.script),
        "out_dir": str(report.out_dir),
        "engine": report.engine,
        "seconds": round(report.seconds, 3),
        "counts": report.counts,
        "meshes": [r.to_json() for r in report.results],
    }
    report.summary_json = report.out_dir / SUMMARY_JSON
    _write_atomically(report.summary_json, json.dumps(data, indent=1, allow_nan=False) + "\n")


def previous_results(out_dir: Path) -> dict[str, dict]:
    """Entries of an earlier run's summary.json that hold an output's quality (status ok, or
    skipped with quality carried over), by output path ({} if none)."""
    path = out_dir / SUMMARY_JSON
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
        return {m["output"]: m for m in data.get("meshes", []) 
                if m.get("status") in ("ok", "skipped") and m.get("after")}
    except (OSError, ValueError, TypeError, KeyError, AttributeError):
        return {}  # no earlier run, or a file we did not write: nothing to carry over
