"""Benchmark: meshlab_smooth Delaunay (2D and 3D) against scipy.spatial.Delaunay (Qhull).

Every case (dimension, size, implementation) runs in its own subprocess, so the
peak resident memory (``resource.getrusage(RUSAGE_SELF).ru_maxrss``) is that of
the case alone; the baseline RSS after imports and warm-up is reported too. Our
code is warmed up first on a small input (numba compilation, or loading the
compiled cache) and that warm-up time is reported separately, not included in
the timing; one extra run per dimension with an empty numba cache directory
measures the full compilation time. Points are uniform random in the unit square/cube, with the same
seed for every implementation.

Usage::

    python benchmarks/bench_delaunay.py                 # 1e4, 1e5, 1e6 in 2D and 3D
    python benchmarks/bench_delaunay.py --quick         # 1e4 and 1e5 only
    python benchmarks/bench_delaunay.py --sizes 20000,200000 --dims 3 --all-methods

Writes a table to stdout and JSON to benchmarks/results/delaunay.json (or --out).
The target is our time within 3x of Qhull's at 1e5 points and above.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
DEFAULT_OUT = HERE / "results" / "delaunay.json"


def _rss_mb():
    # ru_maxrss is in KiB on Linux
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


def child(dim, n, impl, seed, repeats):
    """Run one case in this process and print a JSON line."""
    import numpy as np

    t0 = time.perf_counter()
    if impl == "scipy":
        from scipy.spatial import Delaunay

        def run(p):
            return len(Delaunay(p).simplices)

        Delaunay(np.random.default_rng(1).random((50, dim)))
    else:
        from meshlab_smooth.delaunay import delaunay_2d, delaunay_3d

        method = impl.split(":", 1)[1]
        func = delaunay_2d if dim == 2 else delaunay_3d

        def run(p):
            r = func(p, method=method)
            return len(r.triangles if dim == 2 else r.tets)

        run(np.random.default_rng(1).random((200, dim)))  # numba compile / cache load
    warm = time.perf_counter() - t0
    pts = np.random.default_rng(seed).random((n, dim))
    base = _rss_mb()
    times = []
    count = 0
    for _ in range(repeats):
        t = time.perf_counter()
        count = run(pts)
        times.append(time.perf_counter() - t)
    print(json.dumps({
        "dim": dim, "n": n, "impl": impl, "time_s": min(times), "times_s": times,
        "warmup_s": warm, "rss_base_mb": base, "rss_peak_mb": _rss_mb(), "simplices": count,
    }))


def run_case(dim, n, impl, seed, repeats, timeout, cold_cache=False):
    """Run one case in a subprocess; with ``cold_cache`` numba gets an empty
    cache directory, so the warm-up time is the full compilation time."""
    import tempfile

    cmd = [sys.executable, str(Path(__file__).resolve()), "--child", str(dim), str(n), impl, str(seed), str(repeats)]
    env = dict(os.environ)
    env.setdefault("PYTHONPATH", str(HERE.parent))
    if cold_cache:
        tmp = tempfile.TemporaryDirectory(prefix="numba_cold_")
        env["NUMBA_CACHE_DIR"] = tmp.name
    try:
        out = subprocess.run(cmd, capture_output=True, text=True, timeout=timeout, env=env)
    except subprocess.TimeoutExpired:
        return {"dim": dim, "n": n, "impl": impl, "error": f"timeout after {timeout} s"}
    if out.returncode != 0:
        return {"dim": dim, "n": n, "impl": impl, "error": out.stderr.strip().splitlines()[-1:]}
    res = json.loads(out.stdout.strip().splitlines()[-1])
    if cold_cache:
        res["impl"] += " (cold cache)"
        res["cold_cache"] = True
    return res


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--sizes", default=None, help="comma-separated point counts (default 10000,100000,1000000)")
    ap.add_argument("--quick", action="store_true", help="sizes 10000,100000 and one repeat")
    ap.add_argument("--dims", default="2,3", help="comma-separated dimensions (default 2,3)")
    ap.add_argument("--all-methods", action="store_true", help="also time lawson (2D) and flips (3D)")
    ap.add_argument("--repeats", type=int, default=None, help="repeats per case, best time kept (default 3 below 1e6, else 1)")
    ap.add_argument("--seed", type=int, default=12345)
    ap.add_argument("--timeout", type=float, default=1800.0, help="seconds per case")
    ap.add_argument("--no-compile-time", action="store_true",
                    help="skip the run with an empty numba cache that measures compilation time")
    ap.add_argument("--out", default=str(DEFAULT_OUT))
    ap.add_argument("--child", nargs=5, metavar=("DIM", "N", "IMPL", "SEED", "REPEATS"), help=argparse.SUPPRESS)
    args = ap.parse_args(argv)
    if args.child:
        d, n, impl, seed, rep = args.child
        child(int(d), int(n), impl, int(seed), int(rep))
        return 0
    if args.sizes:
        sizes = [int(float(s)) for s in args.sizes.split(",")]
    elif args.quick:
        sizes = [10_000, 100_000]
    else:
        sizes = [10_000, 100_000, 1_000_000]
    dims = [int(d) for d in args.dims.split(",")]
    rows = []
    compile_rows = []
    for dim in dims:
        if not (args.quick or args.no_compile_time):
            r = run_case(dim, 10_000, "ours:bowyer_watson", args.seed, 1, args.timeout, cold_cache=True)
            compile_rows.append(r)
            print(_format_row(r, None), flush=True)
        impls = ["ours:bowyer_watson", "scipy"]
        if args.all_methods:
            impls.insert(1, "ours:lawson" if dim == 2 else "ours:flips")
        for n in sizes:
            rep = args.repeats or (1 if (n >= 1_000_000 or args.quick) else 3)
            res = {}
            for impl in impls:
                r = run_case(dim, n, impl, args.seed, rep, args.timeout)
                res[impl] = r
                rows.append(r)
                print(_format_row(r, None), flush=True)
            ref = res["scipy"].get("time_s")
            for impl in impls:
                r = res[impl]
                if ref and "time_s" in r:
                    r["ratio_to_scipy"] = r["time_s"] / ref
    print()
    print(_table(rows))
    for r in compile_rows:
        if "warmup_s" in r:
            print(f"numba compilation (empty cache, {r['dim']}D path incl. predicates): {r['warmup_s']:.1f} s")
    summary = [r for r in rows if r["impl"] == "ours:bowyer_watson" and r["n"] >= 100_000 and "ratio_to_scipy" in r]
    ok = all(r["ratio_to_scipy"] <= 3.0 for r in summary)
    print(f"\ntarget (ours:bowyer_watson within 3x of Qhull at n >= 1e5): {'met' if ok else 'NOT met'}")
    out = Path(args.out)
    out.parent.mkdir(parents=True, exist_ok=True)
    meta = {"python": sys.version.split()[0], "platform": platform.platform(), "cpus": os.cpu_count(),
            "seed": args.seed, "date": time.strftime("%Y-%m-%d %H:%M:%S")}
    out.write_text(json.dumps({"meta": meta, "results": rows, "compile": compile_rows, "target_met": ok}, indent=2))
    print(f"wrote {out}")
    return 0


def _format_row(r, _):
    if "error" in r:
        return f"{r['dim']}D n={r['n']:>9} {r['impl']:<20} ERROR {r['error']}"
    return (f"{r['dim']}D n={r['n']:>9} {r['impl']:<20} {r['time_s']:9.3f} s  "
            f"peak {r['rss_peak_mb']:8.1f} MB  warm-up {r['warmup_s']:6.2f} s")


def _table(rows):
    head = f"{'dim':>3} {'n':>9} {'impl':<20} {'time s':>9} {'x Qhull':>8} {'peak MB':>9} {'+MB run':>8} {'warm-up s':>9} {'simplices':>10}"
    lines = [head, "-" * len(head)]
    for r in rows:
        if "error" in r:
            lines.append(f"{r['dim']:>3} {r['n']:>9} {r['impl']:<20} ERROR {r['error']}")
            continue
        ratio = r.get("ratio_to_scipy")
        lines.append(
            f"{r['dim']:>3} {r['n']:>9} {r['impl']:<20} {r['time_s']:9.3f} "
            f"{(f'{ratio:8.2f}' if ratio is not None else '       -')} {r['rss_peak_mb']:9.1f} "
            f"{r['rss_peak_mb'] - r['rss_base_mb']:8.1f} {r['warmup_s']:9.2f} {r['simplices']:>10}"
        )
    return "\n".join(lines)


if __name__ == "__main__":
    sys.exit(main())
