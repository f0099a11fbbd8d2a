"""Simulation reports: plots (figures, never shown), the robot's animation, HTML / Markdown.

Computing and drawing are apart: :mod:`geeros.sim` computes a ``SimResult``; this package
only reads it. ``write_report`` is imported lazily so ``import geeros.report`` stays light.
"""

from __future__ import annotations

from typing import Any


def write_report(*args: Any, **kwargs: Any) -> Any:
    """See :func:`geeros.report.report.write_report`."""
    from geeros.report.report import write_report as _write

    return _write(*args, **kwargs)
