"""The identification's outputs: parameter TOML with provenance, figures, HTML/Markdown report.

:func:`write_identify_report` writes into ``out_dir`` (all at once, through a temporary
directory renamed into place, as :mod:`geeros.report.report` does):

====================== =============================================================
``params.toml``        every parameter (``[params]``, what ``--params FILE`` reads) and
                       ``[identify]``: logs (with SHA-256), date, fitted values, intervals,
                       RMS residuals, the offsets
``report.html``        English report; ``report.fr.html`` French
``report.md``          English Markdown; ``report.fr.md`` French
``fit-<k>.png``        log ``k``: measured, fitted and starting signals, residuals
``intervals.png``      the estimates with their 95 % intervals (Jacobian and bootstrap)
``correlation.png``    the correlation matrix
``summary.json``       the same figures, machine-readable
====================== =============================================================
"""

from __future__ import annotations

import datetime as _dt
import hashlib
import html
import json
import math
import os
import shutil
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.figure import Figure

from geeros import fileio
from geeros.i18n import _t
from geeros.identify.experiments import SENSOR_PARAMETERS
from geeros.params import PARAMETER_SPECS
from geeros.report.report import _json_safe, check_out_dir

#: Coverage of the balancing intervals of J_theta and a measured by
#: benchmarks/identify_coverage.py (20 robots): simulated refits, and the Jacobian's alone.
COVERAGE_SIM = "100 % / 100 % (J_theta / a)"
COVERAGE_JAC = "55 % / 75 %"
#: The ownership marker of an identification's output directory (geeros.fileio).
OUTPUT_KIND = "identify"
_UNITS = {
    "thetames": "g",
    "gyro": "rad/s",
    "omega_RD": "rad/s",
    "omega_RG": "rad/s",
    "V_RD_cmd": "V",
    "V_RG_cmd": "V",
}


def _NOT_ID(lang: str) -> str:
    return _t("Not identifiable from these logs", lang)


def _BASE(lang: str) -> str:
    return _t("base parameters", lang)


@dataclass
class IdentifyFiles:
    """Paths written."""

    out_dir: Path
    params: Path
    html: dict[str, Path]
    markdown: dict[str, Path]
    summary: Path


def unit_of(name: str) -> str:
    """Unit of a fitted quantity."""
    if name in SENSOR_PARAMETERS:
        return SENSOR_PARAMETERS[name][0]
    return PARAMETER_SPECS["K_t" if name == "K" else name].unit


def _fmt(v: float | None) -> str:
    if v is None or not math.isfinite(v):
        return "-" if v is None else ("inf" if v > 0 else "-inf")
    return f"{v:.4g}"


def _ci_source(result: Any, lang: str) -> str:
    """Where the reported 95 % intervals come from."""
    if result.sim_draws:
        return _t(
            "{sim_draws} simulated logs, refitted (bias-corrected)",
            lang,
            sim_draws=result.sim_draws,
        )
    return _t("Jacobian", lang)


def _sha(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def params_toml(result: Any, logs: Sequence[Path], base_name: str) -> str:
    """The parameter file: ``[params]`` (all values) and ``[identify]`` (provenance)."""
    import tomli_w

    prov: dict[str, Any] = {
        "date": _dt.datetime.now(_dt.UTC).strftime("%Y-%m-%dT%H:%M:%SZ"),
        "base": base_name,
        "logs": [f"{p.name} sha256:{_sha(p)}" for p in logs],
        "fitted": list(result.names),
        "identifiable": {k: bool(v) for k, v in result.identifiable.items()},
        "values": dict(result.values),
        "ci95": {
            k: [float(a), float(b)]
            for k, (a, b) in result.ci95.items()
            if math.isfinite(a) and math.isfinite(b)
        },
        "ci95_from": _ci_source(result, "en"),
        "ci95_jacobian": {
            k: [float(a), float(b)]
            for k, (a, b) in (result.ci95_jacobian or result.ci95).items()
            if math.isfinite(a) and math.isfinite(b)
        },
        "ci95_bootstrap": {
            k: [float(v[0]), float(v[1])] for k, v in result.boot95.items() if v is not None
        },
        "quality": {
            "cost": result.cost,
            "dof": result.dof,
            "evaluations": result.nfev,
            "converged": result.success,
            "rms_fit": {e: {s: v[0] for s, v in sig.items()} for e, sig in result.rms.items()},
            "rms_start": {e: {s: v[1] for s, v in sig.items()} for e, sig in result.rms.items()},
        },
    }
    if result.sensors:
        sens = {}
        if "gyro_bias" in result.sensors:
            sens["gyro_bias_dps"] = math.degrees(result.sensors["gyro_bias"])
        if "accel_offset" in result.sensors:
            sens["accel_offset_g"] = result.sensors["accel_offset"]
        prov["sensors"] = sens
    body = tomli_w.dumps({"params": result.params.to_dict(), "identify": _json_safe(prov)})
    head = (
        "# geeros parameter set identified from robot logs (geeros identify).\n"
        "# [params] is what --params FILE reads; [identify] records where it comes from.\n"
        "# The sensor offsets go into a scenario's [sensors] as gyro_bias_dps, "
        "accel_offset_g.\n"
    )
    return head + body


def _fit_figure(
    name: str, exp: Any, pred: Mapping[str, Mapping[str, np.ndarray]], lang: str
) -> Figure:
    sigs = list(exp.signals)
    fig = Figure(figsize=(8.0, 2.0 * len(sigs) + 1.0), layout="constrained")
    meas = exp.measured()
    t = exp.t
    axes = fig.subplots(len(sigs), 2, squeeze=False, sharex=True)
    for k, s in enumerate(sigs):
        ax, axr = axes[k]
        ax.plot(t, meas[s], ".", ms=2, color="k", label=_t("measured", lang))
        ax.plot(t, pred["start"][s], color="tab:gray", lw=1, label=_t("start", lang))
        ax.plot(t, pred["fit"][s], color="tab:blue", lw=1.2, label=_t("fitted", lang))
        ax.set_ylabel(f"{s} ({_UNITS.get(s, 'rad/s')})")
        axr.plot(t, pred["fit"][s] - meas[s], ".", ms=2, color="tab:red")
        axr.axhline(0, color="k", lw=0.5)
        axr.set_ylabel(_t("residual", lang))
        for a in (ax, axr):
            a.grid(True, alpha=0.3)
    axes[0][0].legend(fontsize="small")
    axes[0][0].set_title(name)
    for a in axes[-1]:
        a.set_xlabel(_t("time (s)", lang))
    return fig


def _interval_figure(result: Any, lang: str) -> Figure:
    names = list(result.names)
    fig = Figure(figsize=(7.0, 0.5 * len(names) + 1.5), layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    for k, n in enumerate(names):
        v = result.values[n]
        ref = abs(result.start[n]) if result.start[n] else (abs(v) or 1.0)

        def rel(x: float, v: float = v, ref: float = ref) -> float:
            return (x - v) / ref * 100 if math.isfinite(x) else float("nan")

        lo, hi = result.ci95[n]
        ax.errorbar(
            [0.0],
            [k + 0.1],
            xerr=[[-rel(lo)], [rel(hi)]],
            fmt="o",
            color="tab:blue",
            label=_ci_source(result, lang) if k == 0 else None,
        )
        b = result.boot95.get(n)
        if b is not None:
            ax.errorbar(
                [0.0],
                [k - 0.1],
                xerr=[[-rel(b[0])], [rel(b[1])]],
                fmt="s",
                color="tab:orange",
                label=_t("bootstrap", lang) if k == 0 else None,
            )
    ax.set_yticks(range(len(names)), names)
    ax.set_xlabel(_t("95 % interval around the estimate, % of the starting value", lang))
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize="small")
    return fig


def _corr_figure(result: Any, lang: str) -> Figure:
    names = list(result.names)
    fig = Figure(figsize=(1.0 + 0.7 * len(names), 0.8 + 0.6 * len(names)), layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    im = ax.imshow(np.nan_to_num(result.corr, nan=0.0), vmin=-1, vmax=1, cmap="coolwarm")
    ax.set_xticks(range(len(names)), names, rotation=45)
    ax.set_yticks(range(len(names)), names)
    for i in range(len(names)):
        for j in range(len(names)):
            c = result.corr[i, j]
            ax.text(
                j,
                i,
                "-" if not np.isfinite(c) else f"{c:.2f}",
                ha="center",
                va="center",
                fontsize="small",
            )
    fig.colorbar(im, ax=ax)
    ax.set_title(_t("correlation of the estimates", lang))
    return fig


def _table_rows(result: Any, lang: str) -> list[list[str]]:
    rows = []
    for n in result.names:
        lo, hi = result.ci95[n]
        b = result.boot95.get(n)
        ok = result.identifiable[n]
        rows.append(
            [
                n,
                unit_of(n),
                _fmt(result.start[n]),
                _fmt(result.values[n]),
                f"[{_fmt(lo)}, {_fmt(hi)}]",
                f"[{_fmt(b[0])}, {_fmt(b[1])}]" if b is not None else "-",
                _t("yes", lang) if ok else _t("NO", lang),
            ]
        )
    return rows


def _header(lang: str, result: Any) -> list[str]:
    return [
        _t("parameter", lang),
        _t("unit", lang),
        _t("start", lang),
        _t("estimate", lang),
        "95 % (" + _ci_source(result, lang) + ")",
        _t("95 % (bootstrap)", lang),
        _t("identifiable", lang),
    ]


def _sections(
    result: Any, lang: str, holdout: Mapping[str, Any] | None
) -> list[tuple[str, list[str], list[list[str]]]]:
    """The report's tables: (title, header, rows), rendered in Markdown and HTML alike."""
    rms = [
        [e, s, _UNITS.get(s, ""), f"{start:.4g}", f"{fit:.4g}"]
        for e, sig in result.rms.items()
        for s, (fit, start) in sig.items()
    ]
    out = [
        (_t("Estimates", lang), _header(lang, result), _table_rows(result, lang)),
        (
            _t("Residuals (RMS)", lang),
            ["log", "signal", _t("unit", lang), _t("start", lang),
             _t("fitted", lang)],
            rms,
        ),
    ]  # fmt: skip
    if holdout:
        rows = [
            [e, s, f"{holdout['base'][e][s]:.4g}", f"{v:.4g}"]
            for e, sig in holdout["fitted"].items()
            for s, v in sig.items()
        ]
        out.append(
            (
                _t(
                    "Held-back logs (not fitted; the base parameters with the offsets the fit "
                    "starts from, the logs' means)",
                    lang,
                ),
                ["log", "signal", _BASE(lang), _t("fitted", lang)],
                rows,
            )
        )
    return out


def _intro(result: Any, lang: str, logs: Sequence[Path]) -> list[str]:
    n, m = len(result.names), result.dof + len(result.names)
    caveat = []
    if any(e.kind in ("balance", "yaw") for e in result.experiments):
        if result.sim_draws:
            caveat = [
                _t(
                    "The 95 % intervals come from {sim_draws} logs made again by the twin on the "
                    "estimate, with every sensor effect, and refitted (bias-corrected): on "
                    "simulated balancing logs of 20 known robots "
                    "(benchmarks/identify_coverage.py) they held the truth in {COVERAGE_SIM} of "
                    "cases; the Jacobian's alone, in only {COVERAGE_JAC}. They assume the twin's "
                    "sensor noise.",
                    lang,
                    sim_draws=result.sim_draws,
                    COVERAGE_SIM=COVERAGE_SIM,
                    COVERAGE_JAC=COVERAGE_JAC,
                )
            ]
        else:
            caveat = [
                _t(
                    "Caution: without simulated refits (--simulate 0, or a stand log fitted with "
                    "the balancing ones) the 95 % intervals of balancing logs are the "
                    "Jacobian's, too narrow: on simulated logs of 20 known robots "
                    "(benchmarks/identify_coverage.py) they held the truth in only "
                    "{COVERAGE_JAC} of cases.",
                    lang,
                    COVERAGE_JAC=COVERAGE_JAC,
                )
            ]
    return [
        *caveat,
        _t("Logs fitted: ", lang) + ", ".join(p.name for p in logs),
        _t(
            "Weighted least squares over {m} residuals, {n} unknowns, {nfev} simulations; "
            "converged: {success}.",
            lang,
            m=m,
            n=n,
            nfev=result.nfev,
            success=result.success,
        ),
    ]


def _why(result: Any, lang: str) -> dict[str, str]:
    """The reasons for non-identifiability in ``lang``."""
    return dict(result.why_i18n.get(lang, result.why))


def _title(lang: str) -> str:
    return _t("Identification report", lang)


def _params_note(lang: str) -> str:
    return _t("Parameters: params.toml (use it with --params params.toml).", lang)


def _markdown(
    result: Any, lang: str, figs: Mapping[str, str], logs: Sequence[Path],
    holdout: Mapping[str, Any] | None,
) -> str:  # fmt: skip
    L = [f"# {_title(lang)}", ""]
    for line in _intro(result, lang, logs):
        L += [line, ""]
    for k, (title, head, rows) in enumerate(_sections(result, lang, holdout)):
        L += [f"## {title}", "", "| " + " | ".join(head) + " |", "|" + " --- |" * len(head)]
        L += ["| " + " | ".join(r) + " |" for r in rows]
        L.append("")
        if k == 0 and result.why:
            L += [f"## {_NOT_ID(lang)}", ""]
            L += [f"- **{n}**: {w}" for n, w in _why(result, lang).items()]
            L.append("")
    L += [f"## {_t('Figures', lang)}", ""]
    L += [f"![{k}]({v})" for k, v in figs.items()]
    L += ["", _params_note(lang), ""]
    return "\n".join(L)


def _html(
    result: Any, lang: str, figs: Mapping[str, str], logs: Sequence[Path],
    holdout: Mapping[str, Any] | None, other: str | None,
) -> str:  # fmt: skip
    esc = html.escape
    P = [
        f'<!DOCTYPE html>\n<html lang="{lang}">\n<head>\n<meta charset="utf-8">',
        f"<title>{esc(_title(lang))}</title>",
        "<style>body{font-family:sans-serif;max-width:60rem;margin:2rem auto}"
        "table{border-collapse:collapse}td,th{border:1px solid #ccc;padding:.2rem .5rem}"
        "img{max-width:100%}.no{color:#b00;font-weight:bold}</style>\n</head>\n<body>",
        f"<h1>{esc(_title(lang))}</h1>",
    ]
    if other:
        P.append(f'<p><a href="{other}">{_t("Version française", lang)}</a></p>')
    P += [f"<p>{esc(line)}</p>" for line in _intro(result, lang, logs)]
    no = _t("NO", lang)
    for k, (title, head, rows) in enumerate(_sections(result, lang, holdout)):
        P.append(f"<h2>{esc(title)}</h2><table><tr>")
        P.append("".join(f"<th>{esc(h)}</th>" for h in head) + "</tr>")
        for r in rows:
            cells = "".join(
                f'<td class="no">{esc(c)}</td>' if c == no else f"<td>{esc(c)}</td>" for c in r
            )
            P.append(f"<tr>{cells}</tr>")
        P.append("</table>")
        if k == 0 and result.why:
            P.append(f"<h2>{esc(_NOT_ID(lang))}</h2><ul>")
            P += [f"<li><b>{esc(n)}</b>: {esc(w)}</li>" for n, w in _why(result, lang).items()]
            P.append("</ul>")
    P.append(f"<h2>{_t('Figures', lang)}</h2>")
    P += [f'<figure><img src="{v}" alt="{k}"></figure>' for k, v in figs.items()]
    P.append(f'<p><a href="params.toml">params.toml</a>: {esc(_params_note(lang))}</p>')
    P.append("</body>\n</html>\n")
    return "\n".join(P)


def write_identify_report(
    result: Any,
    out_dir: str | os.PathLike[str],
    logs: Sequence[Path],
    base_name: str,
    lang: str = "both",
    holdout: Mapping[str, Any] | None = None,
) -> IdentifyFiles:
    """Write the parameter file, figures and report of a fit (atomically).

    Raises
    ------
    GeerosInputError
        An output directory that is not empty and holds no previous report.
    """
    langs = ("en", "fr") if lang == "both" else (lang,)
    out = check_out_dir(out_dir, OUTPUT_KIND)
    fileio.clean_stale_temp_dirs(out)  # leftovers of runs killed while writing
    tmp = fileio.temp_dir_beside(out)
    try:
        (tmp / "params.toml").write_text(params_toml(result, logs, base_name), encoding="utf-8")
        figs_by_lang: dict[str, dict[str, str]] = {}
        for lg in langs:
            sfx = "" if lg == "en" else f".{lg}"
            figs: dict[str, str] = {}
            for k, e in enumerate(result.experiments):
                fname = f"fit-{k}{sfx}.png"
                _fit_figure(e.name, e, result.predictions[e.name], lg).savefig(tmp / fname, dpi=90)
                figs[f"fit-{k}"] = fname
            if result.names:
                _interval_figure(result, lg).savefig(tmp / f"intervals{sfx}.png", dpi=90)
                _corr_figure(result, lg).savefig(tmp / f"correlation{sfx}.png", dpi=90)
                figs["intervals"] = f"intervals{sfx}.png"
                figs["correlation"] = f"correlation{sfx}.png"
            figs_by_lang[lg] = figs
        for lg in langs:
            sfx = "" if lg == "en" else f".{lg}"
            md = _markdown(result, lg, figs_by_lang[lg], logs, holdout)
            (tmp / f"report{sfx}.md").write_text(md, encoding="utf-8")
            other = None if len(langs) == 1 else ("report.fr.html" if lg == "en" else "report.html")
            (tmp / f"report{sfx}.html").write_text(
                _html(result, lg, figs_by_lang[lg], logs, holdout, other), encoding="utf-8"
            )
        summary = {
            "kind": OUTPUT_KIND,
            "names": list(result.names),
            "values": result.values,
            "ci95": result.ci95,
            "boot95": result.boot95,
            "identifiable": result.identifiable,
            "why": result.why_i18n.get("en", result.why),
            "rms": result.rms,
            "corr": result.corr,
            "singular_values": result.singular_values,
            "holdout": holdout,
            "logs": [str(p) for p in logs],
        }
        (tmp / "summary.json").write_text(
            json.dumps(_json_safe(summary), indent=2, ensure_ascii=False) + "\n", encoding="utf-8"
        )
        fileio.write_marker(tmp, OUTPUT_KIND, [f.name for f in tmp.iterdir()])
        check_out_dir(out, OUTPUT_KIND)  # again: it may have changed meanwhile
        fileio.replace_dir(tmp, out)
    except BaseException:
        shutil.rmtree(tmp, ignore_errors=True)
        raise
    return IdentifyFiles(
        out,
        out / "params.toml",
        {lg: out / f"report{'' if lg == 'en' else '.' + lg}.html" for lg in langs},
        {lg: out / f"report{'' if lg == 'en' else '.' + lg}.md" for lg in langs},
        out / "summary.json",
    )
