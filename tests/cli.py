"""``carve ARGS`` in this process, for tests: the exit code and what it printed."""

from __future__ import annotations

import io
import sys

from carve.cli import main


def run_carve(*args: str) -> tuple[int, str, str]:
    """The exit code, standard output and standard error of ``carve ARGS``."""
    out, err = io.StringIO(), io.StringIO()
    old = sys.stdout, sys.stderr
    sys.stdout, sys.stderr = out, err
    try:
        code = main(list(args))
    finally:
        sys.stdout, sys.stderr = old
    return code, out.getvalue(), err.getvalue()
