"""The kernel cache guard: cached kernels go when any package source changes."""

from __future__ import annotations

import os

from meshlab_smooth.jit import STAMP_NAME, drop_stale_caches


def test_cached_kernels_are_dropped_when_a_source_changes(tmp_path):
    (tmp_path / "a.py").write_text("x = 1\n")
    (tmp_path / "sub").mkdir()
    (tmp_path / "sub" / "b.py").write_text("y = 2\n")
    cache = tmp_path / "sub" / "__pycache__"
    cache.mkdir()
    (cache / "b.f-1.py311.nbi").write_bytes(b"index")
    (cache / "b.f-1.py311.1.nbc").write_bytes(b"code")
    (cache / "b.cpython-311.pyc").write_bytes(b"bytecode")
    # no stamp yet: the caches cannot be trusted
    assert drop_stale_caches(tmp_path) == 2
    assert (tmp_path / "__pycache__" / STAMP_NAME).is_file()
    assert (cache / "b.cpython-311.pyc").exists()  # Python's own bytecode is left alone
    (cache / "b.f-1.py311.nbi").write_bytes(b"index")
    assert drop_stale_caches(tmp_path) == 0  # unchanged sources keep their kernels
    assert (cache / "b.f-1.py311.nbi").exists()
    # a callee edited in another file: every cached kernel goes
    st = (tmp_path / "a.py").stat()
    os.utime(tmp_path / "a.py", ns=(st.st_atime_ns, st.st_mtime_ns + 10**9))
    assert drop_stale_caches(tmp_path) == 1
    assert not (cache / "b.f-1.py311.nbi").exists()


def test_importing_the_package_compiles_no_tet_kernels():
    # the tet improvement kernels have explicit signatures and compile when their module is
    # imported (~40 s without a cache): the package, its filters and the CLI must not import them
    import subprocess
    import sys

    code = ("import sys, meshlab_smooth, meshlab_smooth.cli.main, meshlab_smooth.study, meshlab_smooth.batch; "
            "print(sorted(m for m in sys.modules if m.startswith('meshlab_smooth.tet.improve.')))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "['meshlab_smooth.tet.improve.budget', 'meshlab_smooth.tet.improve.methods']"
