"""``filter_list`` and ``print_filter_parameter_list``, like pymeshlab's, over native and our filters."""

from __future__ import annotations

import pymeshlab

from ..errors import FilterError
from .registry import closest_filter_names, get_filter, our_filters


def filter_list() -> list[str]:
    """Names of every filter a ``meshlab_smooth.MeshSet`` accepts: pymeshlab's, then ours."""
    return list(pymeshlab.filter_list()) + [s.name for s in our_filters()]


def filter_parameter_list_text(filter_name: str) -> str:
    """The parameter listing of ``filter_name`` (ours or native) as text."""
    spec = get_filter(filter_name)
    if spec is not None:
        return spec.parameter_list_text()
    if filter_name not in pymeshlab.filter_list():
        close = closest_filter_names(filter_name)
        hint = f"; did you mean {', '.join(close)}?" if close else ""
        raise FilterError(f"unknown filter '{filter_name}'{hint}")
    import contextlib
    import io
    import os
    import sys
    import tempfile

    # pymeshlab prints from C++ to the process's stdout: capture file descriptor 1.
    with tempfile.TemporaryFile(mode="w+") as tmp:
        sys.stdout.flush()
        saved = os.dup(1)
        try:
            os.dup2(tmp.fileno(), 1)
            with contextlib.redirect_stdout(io.StringIO()) as py_out:
                pymeshlab.print_filter_parameter_list(filter_name)
            sys.stdout.flush()
        finally:
            os.dup2(saved, 1)
            os.close(saved)
        tmp.seek(0)
        return (tmp.read() + py_out.getvalue()).rstrip()


def print_filter_parameter_list(filter_name: str) -> None:
    """Print the parameters of ``filter_name`` (ours or native) with their defaults."""
    print(filter_parameter_list_text(filter_name))
