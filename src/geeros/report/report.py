"""The simulation report: figures, animation, HTML and Markdown (English and French), data.

:func:`write_report` writes into ``out_dir``:

==================== ===============================================================
``report.html``      English report, self-contained (inline CSS, no scripts); the
                     images are files next to it
``report.fr.html``   French report
``report.md``        English report in Markdown with the same figures
``report.fr.md``     French report in Markdown
``<figure>.png``     English figures (``tilt``, ``speed``, ``yaw_rate``, ``voltages``,
                     ``path``); ``<figure>.fr.png`` the French ones
``animation.gif``    side and top view of the robot (language-neutral)
``summary.json``     the metrics of :meth:`SimResult.metrics`, status, events, meta
``result.csv``       robot 0's signals, time in the first column (MyViz imports it)
``result.parquet``   all robots, long table
==================== ===============================================================

(only the files of the requested language(s)). Everything is written in a temporary
directory next to ``out_dir`` and renamed into place at the end: a failure leaves no
half-written report. An existing ``out_dir`` is replaced only if it is empty or holds a
previous report (its ``summary.json`` says so), never an unrelated directory.
"""

from __future__ import annotations

import html
import json
import math
import os
import shutil
from collections.abc import Iterable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from geeros import fileio
from geeros.errors import GeerosInputError
from geeros.i18n import LazyText, _lt, _t
from geeros.report.plots import EVENT_STYLE, FIGURES

#: summary.json's format tag (the directory's ownership is decided by its marker file,
#: geeros.fileio.MARKER_NAME).
REPORT_MARKER = "geeros_report"
REPORT_VERSION = 1

#: Metric rows of the summary table: key, label (a catalogue message), unit, scale.
METRIC_ROWS: tuple[tuple[str, LazyText, str, float], ...] = (
    ("max_tilt_deg", _lt("maximum tilt"), "deg", 1.0),
    (
        "settling_time_s",
        _lt("settling time (tilt within 1 deg)"),
        "s",
        1.0,
    ),
    ("speed_rms_error", _lt("speed error, RMS"), "cm/s", 100.0),
    (
        "yaw_rate_rms_error",
        _lt("yaw-rate error, RMS"),
        "deg/s",
        180.0 / math.pi,
    ),
    ("peak_voltage", _lt("peak motor voltage"), "V", 1.0),
    (
        "saturation_time_s",
        _lt("time at the voltage / PWM limit"),
        "s",
        1.0,
    ),
)


@dataclass(frozen=True)
class ReportFiles:
    """Paths of a written report."""

    out_dir: Path
    html: dict[str, Path]
    markdown: dict[str, Path]
    figures: dict[str, dict[str, Path]]
    animation: Path | None
    summary: Path
    csv: Path
    parquet: Path

    @property
    def main(self) -> Path:
        """The report to open first: English HTML if written, else French."""
        return self.html.get("en") or self.html["fr"]


def _languages(lang: str) -> tuple[str, ...]:
    if lang == "both":
        return ("en", "fr")
    if lang in ("en", "fr"):
        return (lang,)
    raise GeerosInputError(
        _t("report language must be 'en', 'fr' or 'both', got {lang_!r}", lang_=lang)
    )


def _suffix(lang: str) -> str:
    return "" if lang == "en" else f".{lang}"


def _json_safe(value: Any) -> Any:
    """NaN and infinities as ``None``, NumPy scalars as Python ones (strict JSON)."""
    if isinstance(value, dict):
        return {str(k): _json_safe(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_json_safe(v) for v in value]
    if isinstance(value, np.ndarray):
        return _json_safe(value.tolist())
    if isinstance(value, np.generic):
        value = value.item()
    if isinstance(value, float) and not math.isfinite(value):
        return None
    if isinstance(value, bool | int | float | str) or value is None:
        return value
    return str(value)


def summary_dict(result: Any, scenario: Any = None) -> dict[str, Any]:
    """What ``summary.json`` holds: metrics per robot, status, events, meta, parameters."""
    return _json_safe(
        {
            REPORT_MARKER: REPORT_VERSION,
            "scenario": _scenario_name(result, scenario),
            "n_robots": int(result.n),
            "duration_s": float(result.t[-1] - result.t[0]) if len(result.t) else 0.0,
            "status": [str(s) for s in result.status],
            "metrics": result.metrics(),
            "events": [
                {"t": e.t, "robot": e.robot, "name": e.name, "detail": e.detail}
                for e in result.events
            ],
            "meta": result.meta,
            "params": [
                {"name": p.name, **p.to_dict()} for p in result.params if hasattr(p, "to_dict")
            ],
        }
    )


def _scenario_name(result: Any, scenario: Any) -> str:
    # The scenario object, else the engine's meta ("name"; "scenario" in hand-built results).
    candidates = [
        getattr(scenario, "name", None),
        result.meta.get("scenario"),
        result.meta.get("name"),
    ]
    for name in candidates:
        if name:
            return str(name)
    return "simulation"


def _scenario_description(scenario: Any, lang: str) -> str:
    if scenario is None:
        return ""
    for attr in (f"description_{lang}", "description"):
        text = getattr(scenario, attr, None)
        if text:
            return str(text)
    return ""


def _fmt_metric(value: Any, scale: float) -> str:
    if value is None or (isinstance(value, float) and not math.isfinite(value)):
        return "-"
    return f"{float(value) * scale:.3g}"


def _outcome(m: dict[str, Any], status: str, lang: str) -> str:
    if m.get("fell"):
        t = m.get("fall_time_s")
        when = f" t = {t:.2f} s" if isinstance(t, float) and math.isfinite(t) else ""
        return _t("FELL at{when}", lang, when=when)
    if status == "diverged":
        return _t("DIVERGED (numerical)", lang)
    return _t("stayed up", lang)


def _csv_note(lang: str) -> str:
    return _t("robot 0, time in the first column", lang)


def _parquet_note(lang: str) -> str:
    return _t("all robots, long table", lang)


def _write_text(path: Path, text: str) -> None:
    path.write_text(text, encoding="utf-8")


def _render_markdown(
    result: Any, scenario: Any, lang: str, figures: dict[str, str], animation: str | None
) -> str:
    name = _scenario_name(result, scenario)
    metrics = result.metrics()
    lines = [f"# {_t('Simulation report', lang)}: {name}", ""]
    desc = _scenario_description(scenario, lang)
    if desc:
        lines += [desc, ""]
    lines += [*_context_lines(result, lang, md=True), ""]
    lines += [f"## {_t('Summary', lang)}", ""]
    header = [_t("metric", lang), _t("unit", lang)]
    header += [f"{_t('robot', lang)} {i}" for i in range(result.n)]
    lines += ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    lines.append(
        "| "
        + " | ".join(
            [_t("outcome", lang), ""]
            + [_outcome(m, str(s), lang) for m, s in zip(metrics, result.status, strict=True)]
        )
        + " |"
    )
    for key, label, unit, scale in METRIC_ROWS:
        row = [label.text(lang), unit] + [_fmt_metric(m[key], scale) for m in metrics]
        lines.append("| " + " | ".join(row) + " |")
    lines += ["", f"## {_t('Events', lang)}", ""]
    lines += _event_lines(result, lang, md=True)
    lines += ["", f"## {_t('Figures', lang)}", ""]
    for spec in FIGURES:
        lines += [f"### {spec.caption(lang)}", "", f"![{spec.key}]({figures[spec.key]})", ""]
    if animation is not None:
        lines += [
            f"## {_t('Animation', lang)}",
            "",
            _t("Side view (left) and top view (right).", lang),
            "",
            f"![animation]({animation})",
            "",
        ]
    lines += [f"## {_t('Data', lang)}", ""]
    lines += [
        f"- `result.csv`: {_csv_note(lang)}",
        f"- `result.parquet`: {_parquet_note(lang)}",
        f"- `summary.json`: {_t('metrics', lang)}",
        "",
    ]
    return "\n".join(lines)


def _context_lines(result: Any, lang: str, md: bool) -> list[str]:
    meta = result.meta
    items = []
    if "controller" in meta:
        items.append((_t("controller", lang), str(meta["controller"])))
    items.append((_t("duration", lang), f"{float(result.t[-1] - result.t[0]):.2f} s"))
    items.append((_t("robots", lang), str(result.n)))
    if "seed" in meta:
        items.append((_t("random seed", lang), str(meta["seed"])))
    if result.params:
        items.append((_t("parameters", lang), str(getattr(result.params[0], "name", ""))))
    if "sensors" in meta:
        items.append((_t("sensors", lang), str(meta["sensors"])))
    if md:
        return [f"- {k}: {v}" for k, v in items]
    return [f"<tr><th>{html.escape(k)}</th><td>{html.escape(v)}</td></tr>" for k, v in items]


def _event_lines(result: Any, lang: str, md: bool) -> list[str]:
    rows = []
    for e in result.events:
        style = EVENT_STYLE.get(e.name)
        label = style[1].text(lang) if style else e.name
        rows.append((f"{e.t:.2f}", str(e.robot), label, e.detail))
    if not rows:
        return [_t("None.", lang)] if md else [f"<p>{_t('None.', lang)}</p>"]
    head = (
        _t("time (s)", lang),
        _t("robot", lang),
        _t("event", lang),
        _t("detail", lang),
    )
    if md:
        out = ["| " + " | ".join(head) + " |", "|---|---|---|---|"]
        out += ["| " + " | ".join(r) + " |" for r in rows]
        return out
    out = ["<table>", "<tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in head) + "</tr>"]
    out += ["<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in r) + "</tr>" for r in rows]
    return [*out, "</table>"]


_CSS = """
body { font-family: system-ui, sans-serif; max-width: 60rem; margin: 2rem auto; padding: 0 1rem;
       color: #222; line-height: 1.45; }
table { border-collapse: collapse; margin: 0.5rem 0 1rem; }
th, td { border: 1px solid #ccc; padding: 0.25rem 0.6rem; text-align: left; }
th { background: #f3f3f3; }
figure { margin: 1rem 0 2rem; }
figure img { max-width: 100%; }
figcaption { font-size: 0.9rem; color: #555; }
.fell { color: #b00; font-weight: bold; }
.ok { color: #070; font-weight: bold; }
"""


def _render_html(
    result: Any,
    scenario: Any,
    lang: str,
    figures: dict[str, str],
    animation: str | None,
    other: str | None,
) -> str:
    name = html.escape(_scenario_name(result, scenario))
    metrics = result.metrics()
    title = f"{_t('Simulation report', lang)}: {name}"
    parts = [
        f'<!DOCTYPE html>\n<html lang="{lang}">\n<head>\n<meta charset="utf-8">',
        f"<title>{title}</title>\n<style>{_CSS}</style>\n</head>\n<body>",
        f"<h1>{title}</h1>",
    ]
    if other is not None:
        parts.append(f'<p><a href="{other}">{_t("Version française", lang)}</a></p>')
    desc = _scenario_description(scenario, lang)
    if desc:
        parts.append(f"<p>{html.escape(desc)}</p>")
    parts += ["<table>", *_context_lines(result, lang, md=False), "</table>"]
    parts.append(f"<h2>{_t('Summary', lang)}</h2>")
    head = [_t("metric", lang), _t("unit", lang)]
    head += [f"{_t('robot', lang)} {i}" for i in range(result.n)]
    parts += ["<table>", "<tr>" + "".join(f"<th>{html.escape(h)}</th>" for h in head) + "</tr>"]
    cells = "".join(
        f'<td class="{"fell" if m.get("fell") or s == "diverged" else "ok"}">'
        f"{html.escape(_outcome(m, str(s), lang))}</td>"
        for m, s in zip(metrics, result.status, strict=True)
    )
    parts.append(f"<tr><td>{_t('outcome', lang)}</td><td></td>{cells}</tr>")
    for key, label, unit, scale in METRIC_ROWS:
        vals = "".join(f"<td>{_fmt_metric(m[key], scale)}</td>" for m in metrics)
        parts.append(f"<tr><td>{html.escape(label.text(lang))}</td><td>{unit}</td>{vals}</tr>")
    parts.append("</table>")
    parts.append(f"<h2>{_t('Events', lang)}</h2>")
    parts += _event_lines(result, lang, md=False)
    parts.append(f"<h2>{_t('Figures', lang)}</h2>")
    if result.n > 1:
        parts.append(f"<p>{_t('Figures show robot 0.', lang)}</p>")
    for spec in FIGURES:
        cap = html.escape(spec.caption(lang))
        parts.append(
            f'<figure id="fig-{spec.key}"><img src="{figures[spec.key]}" alt="{cap}">'
            f"<figcaption>{cap}</figcaption></figure>"
        )
    if animation is not None:
        cap = _t("Side view (left) and top view (right).", lang)
        parts.append(f"<h2>{_t('Animation', lang)}</h2>")
        parts.append(
            f'<figure id="fig-animation"><img src="{animation}" alt="{cap}">'
            f"<figcaption>{cap}</figcaption></figure>"
        )
    parts.append(f"<h2>{_t('Data', lang)}</h2><ul>")
    parts.append(f'<li><a href="result.csv">result.csv</a>: {_csv_note(lang)}</li>')
    parts.append(f'<li><a href="result.parquet">result.parquet</a>: {_parquet_note(lang)}</li>')
    parts.append(f'<li><a href="summary.json">summary.json</a>: {_t("metrics", lang)}</li>')
    parts.append("</ul>\n</body>\n</html>\n")
    return "\n".join(parts)


def check_out_dir(out_dir: str | os.PathLike[str], kind: str = "report") -> Path:
    """Refuse an output directory that holds anything but a previous report (of ``kind``,
    the tool's ownership marker: ``"report"`` for ``simulate``, ``"identify"``...).

    A directory is replaced only when it is empty or a previous report and nothing else,
    as its parsed ownership marker says (:func:`geeros.fileio.owned`); a user's own files
    are never removed.

    Raises
    ------
    GeerosInputError
        If the path is a file or a link, or a non-empty directory that is not wholly a
        previous report.
    """
    p = fileio.check_output_path(out_dir, _t("output path"))
    if not p.exists():
        return p
    if not p.is_dir():
        raise GeerosInputError(_t("output path {p!r} exists and is not a directory", p=str(p)))
    if not any(p.iterdir()) or fileio.owned(p, kind):
        return p
    raise GeerosInputError(
        _t(
            "output directory {p!r} is not empty and is not wholly a previous report; choose "
            "another one (it would be replaced)",
            p=str(p),
        )
    )


def write_report(
    result: Any,
    out_dir: str | os.PathLike[str],
    lang: str = "both",
    scenario: Any = None,
    animation: bool = True,
    robot: int = 0,
    figure_languages: Iterable[str] | None = None,
) -> ReportFiles:
    """Write the report of a run (figures, animation, HTML, Markdown, summary, data).

    Parameters
    ----------
    result : SimResult
        The run.
    out_dir : path-like
        Output directory; created, or replaced if it holds a previous report.
    lang : {"en", "fr", "both"}
        Report language(s).
    scenario : Scenario, optional
        The scenario run, for its name and description.
    animation : bool
        Write ``animation.gif`` (the slowest part, a few seconds for a 15 s run).
    robot : int
        The robot shown in the figures and the CSV.
    figure_languages : iterable of str, optional
        Languages to draw the figures in (default: those of the report).

    Returns
    -------
    ReportFiles

    Raises
    ------
    GeerosInputError
        Bad language, or an output directory that is not ours to replace.
    """
    langs = _languages(lang)
    fig_langs = tuple(figure_languages) if figure_languages is not None else langs
    out = check_out_dir(out_dir)
    fileio.clean_stale_temp_dirs(out)  # leftovers of runs killed while writing
    tmp = fileio.temp_dir_beside(out)
    try:
        figures: dict[str, dict[str, str]] = {}
        for lg in fig_langs:
            figures[lg] = {}
            for spec in FIGURES:
                fig = spec.plot(result, robot=robot, lang=lg)
                fname = f"{spec.key}{_suffix(lg)}.png"
                fig.savefig(tmp / fname, dpi=100)
                figures[lg][spec.key] = fname
        anim_name: str | None = None
        if animation:
            from geeros.report.animation import write_animation

            write_animation(result, tmp / "animation.gif", robot=robot)
            anim_name = "animation.gif"
        summary = summary_dict(result, scenario)
        _write_text(tmp / "summary.json", json.dumps(summary, indent=2, ensure_ascii=False) + "\n")
        result.to_csv(tmp / "result.csv", robot=robot)
        result.to_parquet(tmp / "result.parquet")
        for lg in langs:
            figs = figures.get(lg) or figures[fig_langs[0]]
            other = None
            if len(langs) == 2:
                other = "report.fr.html" if lg == "en" else "report.html"
            _write_text(
                tmp / f"report{_suffix(lg)}.html",
                _render_html(result, scenario, lg, figs, anim_name, other),
            )
            _write_text(
                tmp / f"report{_suffix(lg)}.md",
                _render_markdown(result, scenario, lg, figs, anim_name),
            )
        fileio.write_marker(tmp, "report", [f.name for f in tmp.iterdir()])
        check_out_dir(out)  # again: it may have changed while the report was drawn
        fileio.replace_dir(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return ReportFiles(
        out_dir=out,
        html={lg: out / f"report{_suffix(lg)}.html" for lg in langs},
        markdown={lg: out / f"report{_suffix(lg)}.md" for lg in langs},
        figures={lg: {k: out / v for k, v in f.items()} for lg, f in figures.items()},
        animation=(out / anim_name) if anim_name else None,
        summary=out / "summary.json",
        csv=out / "result.csv",
        parquet=out / "result.parquet",
    )
