"""A study's report: HTML in English and French, matplotlib figures, written all at once.

Figures (computed here, drawn with matplotlib, never shown): the region of attraction
(region studies: each robot a point, up or fallen, on the two initial states), the
probability of staying up against each varied quantity (binned, with a 95 % Wilson band),
histograms of the metrics, the recorded signals of up to :data:`TRACES` recorded robots
against time when the study has a ``[record]`` (the tilt first, angles in degrees), and a
table of the worst robots with the command that re-runs each one with its full signals.
"""

from __future__ import annotations

import html
import os
import shutil
from pathlib import Path
from typing import Any

import numpy as np

from geeros.fileio import (
    clean_stale_temp_dirs,
    json_text,
    replace_dir,
    temp_dir_beside,
    write_marker,
)
from geeros.i18n import _lt, _pt, _t
from geeros.study.chunk import METRICS
from geeros.study.runner import wilson
from geeros.study.spec import StudySpec

_HIST = ("max_tilt_deg", "settling_time_s", "speed_rms_error", "peak_voltage",
         "saturation_time_s", "final_x_m")  # fmt: skip
_LABELS = {
    "max_tilt_deg": (_lt("max tilt (deg)")),
    "settling_time_s": (_lt("settling time (s)")),
    "speed_rms_error": (_lt("speed error RMS (m/s)")),
    "yaw_rate_rms_error": (_lt("yaw-rate error RMS (rad/s)")),
    "peak_voltage": (_lt("peak voltage (V)")),
    "saturation_time_s": (_lt("time saturated (s)")),
    "fall_time_s": (_lt("fall time (s)")),
    "final_x_m": (_lt("final x (m)")),
    "final_y_m": (_lt("final y (m)")),
    "fell": (_lt("fell")),
}
WORST = 10
#: Recorded robots drawn in the report's signal figure (the first ones).
TRACES = 20
#: Recorded signals drawn (the first ones, in the engine's order: the tilt ``theta`` first).
TRACE_SIGNALS = 6
#: Angle units shown in degrees.
_DEG = {"rad": "deg", "rad/s": "deg/s"}


def binned_p_up(x: np.ndarray, up: np.ndarray, bins: int = 10) -> dict[str, np.ndarray]:
    """Probability of staying up in equal-width bins of ``x``, with a 95 % Wilson band.

    >>> b = binned_p_up(np.array([0., 1, 2, 3]), np.array([True, True, False, False]), 2)
    >>> b["p"].tolist(), b["n"].tolist()
    ([1.0, 0.0], [2, 2])
    """
    edges = np.linspace(np.min(x), np.max(x), bins + 1) if np.ptp(x) > 0 else np.array(
        [x[0] - 0.5, x[0] + 0.5])  # fmt: skip
    idx = np.clip(np.searchsorted(edges, x, side="right") - 1, 0, len(edges) - 2)
    n = np.bincount(idx, minlength=len(edges) - 1)
    k = np.bincount(idx, weights=up.astype(float), minlength=len(edges) - 1)
    keep = n > 0
    band = np.array([wilson(int(kk), int(nn)) for kk, nn in zip(k[keep], n[keep], strict=True)])
    return {"centre": 0.5 * (edges[:-1] + edges[1:])[keep], "p": k[keep] / n[keep],
            "n": n[keep], "low": band[:, 0], "high": band[:, 1]}  # fmt: skip


def _figures(spec: StudySpec, cols: dict[str, np.ndarray], tmp: Path, lang: str,
             traces: Any = None) -> list[tuple[str, str]]:  # fmt: skip
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    sfx = "" if lang == "en" else f".{lang}"
    up = cols["status"] == "ok"
    out: list[tuple[str, str]] = []
    if spec.kind == "region":
        vx, vy = spec.input_columns
        fig, ax = plt.subplots(figsize=(6.4, 5.0))
        ax.scatter(cols[vx][up], cols[vy][up], s=14, c="tab:green",
                   label=_t("stayed up", lang))  # fmt: skip
        ax.scatter(cols[vx][~up], cols[vy][~up], s=14, c="tab:red", marker="x",
                   label=_t("fell or failed", lang))  # fmt: skip
        ax.set_xlabel(vx)
        ax.set_ylabel(vy)
        ax.set_title(_t("Region of attraction", lang))
        ax.legend(loc="upper right")
        fig.tight_layout()
        name = f"region{sfx}.png"
        fig.savefig(tmp / name, dpi=100)
        plt.close(fig)
        out.append(
            (
                name,
                _t("Region of attraction (points of every refinement round)", lang),
            )
        )
    for var in spec.input_columns:
        x = cols[var]
        b = binned_p_up(x, up)
        fig, ax = plt.subplots(figsize=(6.4, 3.6))
        ax.fill_between(b["centre"], b["low"], b["high"], alpha=0.3,
                        label=_t("95 % Wilson band", lang))  # fmt: skip
        ax.plot(b["centre"], b["p"], "o-", label=_t("P(stay up)", lang))
        ax.set_ylim(-0.02, 1.02)
        ax.set_xlabel(var)
        ax.set_ylabel(_t("probability of staying up", lang))
        ax.legend(loc="lower left")
        fig.tight_layout()
        name = f"p_up_{var.replace('.', '_')}{sfx}.png"
        fig.savefig(tmp / name, dpi=100)
        plt.close(fig)
        out.append((name, _t(
            "Probability of staying up against {var}",
            lang,
            var=var
        )))  # fmt: skip
    fig, axes = plt.subplots(2, 3, figsize=(10, 5.6))
    for ax, m in zip(axes.ravel(), _HIST, strict=True):
        v = cols[m].astype(float)
        v = v[np.isfinite(v)]
        if v.size:
            ax.hist(v, bins=min(30, max(5, v.size // 5)))
        ax.set_xlabel(_LABELS[m].text(lang))
    fig.suptitle(_t("Metrics over the robots", lang))
    fig.tight_layout()
    name = f"histograms{sfx}.png"
    fig.savefig(tmp / name, dpi=100)
    plt.close(fig)
    out.append((name, _t("Histograms of the metrics", lang)))
    if traces is not None and len(traces):
        out.append(_trace_figure(traces, tmp, sfx, lang, plt))
    return out


def _trace_figure(traces: Any, tmp: Path, sfx: str, lang: str, plt: Any) -> tuple[str, str]:
    """The recorded signals of the recorded robots against time, one axis per signal."""
    units = traces.attrs["units"]
    names = [c for c in traces.columns if c not in ("robot", "t")]
    names = sorted(names, key=lambda c: c != "theta")[:TRACE_SIGNALS]
    fig, axes = plt.subplots(len(names), 1, figsize=(8, 2.2 * len(names) + 0.6), sharex=True,
                             squeeze=False)  # fmt: skip
    robots = traces["robot"].unique()
    for ax, n in zip(axes[:, 0], names, strict=True):
        scale = np.degrees(1.0) if units[n] in _DEG else 1.0
        for k in robots:
            one = traces[traces["robot"] == k]
            ax.plot(one["t"], one[n] * scale, lw=0.8, label=f"{k}")
        ax.set_ylabel(f"{n} ({_DEG.get(units[n], units[n])})")
    axes[-1, 0].set_xlabel("t (s)")
    if len(robots) <= 10:
        axes[0, 0].legend(title=_t("robot", lang), loc="upper right", fontsize="small")
    fig.tight_layout()
    name = f"signals{sfx}.png"
    fig.savefig(tmp / name, dpi=100)
    plt.close(fig)
    return name, _t("Recorded signals of robots {robots} ([record])", lang,
                    robots=", ".join(str(k) for k in robots))  # fmt: skip


def worst_robots(cols: dict[str, np.ndarray], count: int = WORST) -> np.ndarray:
    """Row indices of the worst robots: failed first (earliest fall), then largest tilt."""
    up = cols["status"] == "ok"
    fall = np.where(np.isfinite(cols["fall_time_s"]), cols["fall_time_s"], np.inf)
    tilt = np.nan_to_num(cols["max_tilt_deg"].astype(float), nan=np.inf)
    order = np.lexsort((-tilt, fall, up))
    return order[:count]


def _html(spec: StudySpec, cols: dict[str, np.ndarray], summary: dict[str, Any],
          figs: list[tuple[str, str]], lang: str, other: str) -> str:  # fmt: skip
    rec = spec.record
    e = html.escape
    desc = spec.description_fr if lang == "fr" and spec.description_fr else spec.description_en
    s = summary["status"]
    lo, hi = summary["p_up_wilson95"]
    kinds = {"monte_carlo": (_lt("Monte Carlo")), "sweep": (_lt("grid sweep")),
             "region": (_lt("region of attraction"))}  # fmt: skip
    parts = [
        "<!DOCTYPE html>",
        f'<html lang="{lang}">',
        '<head><meta charset="utf-8">',
        f"<title>{e(spec.name)}</title>",
        "<style>body{font-family:sans-serif;max-width:60em;margin:auto}"
        "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:2px 6px}</style>",
        "</head><body>",
        f'<p><a href="{other}">{"English" if lang == "fr" else "Français"}</a></p>',
        f"<h1>{_t('Study', lang)} {e(spec.name)}</h1>",
        f"<p>{e(desc)}</p>" if desc else "",
        f"<p>{_t('Kind', lang)}: {kinds[spec.kind].text(lang)}; "
        f"{_t('base scenario', lang)}: {e(spec.base.name)} "
        f"({spec.base.config.duration:g} s); "
        f"{_t('varied', lang)}: {e(', '.join(spec.input_columns))}</p>",
        f"<h2>{_t('Outcome', lang)}</h2>",
        f"<p>{summary['robots']} {_t('robots', lang)}: {s['ok']} "
        f"{_pt('count of robots', 'stayed up', lang)}, "
        f"{s['fell']} {_pt('count of robots', 'fell', lang)}, "
        f"{s['diverged']} {_pt('count of robots', 'diverged', lang)}, "
        f"{s['invalid']} {_t('invalid inputs', lang)}. "
        f"{_t('Probability of staying up', lang)}: "
        f"{summary['p_up']:.3f} (95 %: {lo:.3f}-{hi:.3f}).</p>",
    ]
    for name, caption in figs:
        parts.append(f'<figure><img src="{name}" alt="{e(caption)}">'
                     f"<figcaption>{e(caption)}</figcaption></figure>")  # fmt: skip
    parts.append(f"<h2>{_t('Worst cases', lang)}</h2>")
    parts.append(
        f"<p>{_t('Re-run one with its full signals:', lang)} "
        "<code>geeros simulate --from-study DIR --robot K</code></p>"
    )
    head = ["robot", *spec.input_columns, "status", "max_tilt_deg", "fall_time_s",
            "settling_time_s", "peak_voltage"]  # fmt: skip
    parts.append("<table><tr>" + "".join(f"<th>{e(h)}</th>" for h in head) + "</tr>")
    for j in worst_robots(cols):
        cells = []
        for h in head:
            v = cols[h][j]
            cells.append(str(v) if h in ("robot", "status") else f"{float(v):.4g}")
        parts.append("<tr>" + "".join(f"<td>{e(c)}</td>" for c in cells) + "</tr>")
    parts.append("</table>")
    parts.append(f"<h2>{_t('Data', lang)}</h2><ul>"
                 f"<li><a href=\"../robots.parquet\">robots.parquet</a>: "
                 f"{_t('one row per robot: inputs, metrics, status', lang)}</li>"
                 f"<li><a href=\"../summary.json\">summary.json</a></li>")  # fmt: skip
    if rec is not None:
        parts.append('<li><a href="../signals.parquet">signals.parquet</a>: '
                     + e(_t("recorded signals {signals} every {every} tick(s), one row per "
                            "robot and sample (geeros.study.load_signals)", lang,
                            signals=", ".join(rec.signals), every=rec.every))
                     + "</li>")  # fmt: skip
    parts.append("</ul>")
    parts.append("</body></html>\n")
    return "\n".join(p for p in parts if p)


def write_study_report(spec: StudySpec, cols: dict[str, np.ndarray], summary: dict[str, Any],
                       out_dir: str | os.PathLike[str], traces: Any = None) -> Path:  # fmt: skip
    """Write ``report.html``, ``report.fr.html`` and the figures into ``out_dir`` at once
    (built in a temporary folder beside it, then moved in place); returns the English page.

    ``traces``: recorded signals to draw (:func:`geeros.study.signals.load_signals`, long
    pandas layout), or ``None``."""
    out = Path(out_dir)
    clean_stale_temp_dirs(out)
    tmp = temp_dir_beside(out)
    try:
        for lang in ("en", "fr"):
            figs = _figures(spec, cols, tmp, lang, traces)
            page = "report.html" if lang == "en" else "report.fr.html"
            other = "report.fr.html" if lang == "en" else "report.html"
            (tmp / page).write_text(_html(spec, cols, summary, figs, lang, other), encoding="utf-8")
        (tmp / "summary.json").write_text(json_text(summary) + "\n", encoding="utf-8")
        write_marker(tmp, "study-report", [p.name for p in tmp.iterdir()])
        replace_dir(tmp, out)  # the study directory is ours (its manifest was checked)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return out / "report.html"


__all__ = ["METRICS", "TRACES", "binned_p_up", "worst_robots", "write_study_report"]
