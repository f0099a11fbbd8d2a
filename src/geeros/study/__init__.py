"""Studies at scale: Monte Carlo, grid sweeps and regions of attraction over many robots.

``geeros study STUDY.toml`` (:func:`geeros.study.runner.run_study`): a base scenario plus
what varies (:mod:`geeros.study.spec`, schema in ``docs/studies.md``), the robots' inputs
(:mod:`geeros.study.plan`), chunks run through the engine (:mod:`geeros.study.chunk`, the
one place a study touches it), on local processes or a Dask cluster, resumable
(:mod:`geeros.study.runner`), and a report (:mod:`geeros.study.report`). The signals a
study records (``[record]``) are returned by :func:`load_signals`
(:mod:`geeros.study.signals`).
"""

from geeros.study.signals import load_signals

__all__ = ["load_signals"]
