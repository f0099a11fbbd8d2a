"""Time plots and the top-view path of a simulation, as matplotlib figures.

Each function takes a :class:`~geeros.sim.result.SimResult` and returns a
:class:`matplotlib.figure.Figure` built without ``pyplot`` (no global state, no window,
never ``plt.show()``): save it with ``fig.savefig(path)``. Signals are shown in the units a
user reads on the robot's dashboard: degrees, cm/s, deg/s. Events (start of control, push,
payload, fall) are marked on every time plot.

Examples
--------
>>> from geeros.report.plots import FIGURES
>>> [spec.key for spec in FIGURES]
['tilt', 'speed', 'yaw_rate', 'voltages', 'path']
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure

from geeros.i18n import LazyText, _lt, _t
from geeros.robot import CM_PER_M, PWM_FULL_SCALE

#: Event styles: colour and label (a catalogue message).
EVENT_STYLE: dict[str, tuple[str, LazyText]] = {
    "start": ("tab:green", _lt("start")),
    "push": ("tab:orange", _lt("push")),
    "payload": ("tab:purple", _lt("payload")),
    "fall": ("tab:red", _lt("fall")),
    "diverged": ("tab:red", _lt("diverged")),
}

_SIZE = (8.0, 3.2)  # inches: wide and short, time plots stacked in a report page


def _new_figure(n_rows: int = 1) -> tuple[Figure, list[Axes]]:
    fig = Figure(figsize=(_SIZE[0], _SIZE[1] * (1 + 0.6 * (n_rows - 1))), layout="constrained")
    axes = [fig.add_subplot(n_rows, 1, k + 1) for k in range(n_rows)]
    for ax in axes[1:]:
        ax.sharex(axes[0])
    return fig, axes


def _sig(result: Any, name: str, robot: int) -> np.ndarray:
    # Signals every engine run records (true states, references, applied voltages).
    return np.asarray(result.signals[name])[:, robot]


def _opt(result: Any, name: str, robot: int) -> np.ndarray | None:
    # Signals a result may lack (a hand-built result, the ideal-sensor engine).
    arr = result.signals.get(name)
    return None if arr is None else np.asarray(arr)[:, robot]


def _mark_events(ax: Axes, result: Any, robot: int, lang: str | None) -> None:
    seen: set[str] = set()
    for ev in result.events:
        if ev.robot != robot or ev.name not in EVENT_STYLE:
            continue
        colour, text = EVENT_STYLE[ev.name]
        label = text.text(lang) if ev.name not in seen else None
        seen.add(ev.name)
        ax.axvline(ev.t, color=colour, linestyle="--", linewidth=1.0, alpha=0.8, label=label)


def _finish(axes: list[Axes], lang: str | None) -> None:
    for ax in axes:
        ax.grid(True, alpha=0.3)
        ax.legend(loc="best", fontsize="small")
    axes[-1].set_xlabel(_t("time (s)", lang))


def plot_tilt(result: Any, robot: int = 0, lang: str | None = None) -> Figure:
    """Tilt ``theta`` (true) and the estimator's ``theta_est``, in degrees.

    Parameters
    ----------
    result : SimResult
        The run.
    robot : int
        Robot index.
    lang : {"en", "fr"}, optional
        Language of the labels.
    """
    fig, (ax,) = _new_figure()
    ax.plot(result.t, np.degrees(_sig(result, "theta", robot)), label=_t("true", lang))
    est = _opt(result, "theta_est", robot)
    if est is not None:
        ax.plot(result.t, np.degrees(est), "--", label=_t("estimated", lang))
    ax.set_ylabel(_t("tilt (deg)", lang))
    ax.set_title(_t("Tilt, true and estimated", lang))
    _mark_events(ax, result, robot, lang)
    _finish([ax], lang)
    return fig


def _plot_tracking(result: Any, robot: int, lang: str | None, names: tuple[str, str, str],
                   to_unit: Any, ylabel: str, title: str) -> Figure:  # fmt: skip
    """A true signal, its measurement (if recorded) and its set-point, in display units."""
    true, measured, reference = names
    fig, (ax,) = _new_figure()
    ax.plot(result.t, to_unit(_sig(result, true, robot)), label=_t("true", lang))
    meas = _opt(result, measured, robot)
    if meas is not None:
        ax.plot(result.t, to_unit(meas), alpha=0.7, linewidth=0.8,
                label=_t("measured (encoders)", lang))  # fmt: skip
    ax.plot(result.t, to_unit(_sig(result, reference, robot)), "k--",
            label=_t("set-point", lang))  # fmt: skip
    ax.set_ylabel(ylabel)
    ax.set_title(title)
    _mark_events(ax, result, robot, lang)
    _finish([ax], lang)
    return fig


def plot_speed(result: Any, robot: int = 0, lang: str | None = None) -> Figure:
    """Longitudinal speed ``v_m``, the measured ``vx`` and the set-point, in cm/s.

    Parameters
    ----------
    result : SimResult
        The run.
    robot : int
        Robot index.
    lang : {"en", "fr"}, optional
        Language of the labels.
    """
    return _plot_tracking(
        result, robot, lang, ("v_m", "vx_meas", "vxref"), lambda v: CM_PER_M * v,
        _t("speed (cm/s)", lang),
        _t("Longitudinal speed and set-point", lang),
    )  # fmt: skip


def plot_yaw_rate(result: Any, robot: int = 0, lang: str | None = None) -> Figure:
    """Yaw rate ``xi`` (> 0 turning left), the measured one and the set-point, in deg/s.

    Parameters
    ----------
    result : SimResult
        The run.
    robot : int
        Robot index.
    lang : {"en", "fr"}, optional
        Language of the labels.
    """
    return _plot_tracking(
        result, robot, lang, ("xi", "xi_meas", "xiref"), np.degrees,
        _t("yaw rate (deg/s, > 0 left)", lang),
        _t("Yaw rate and set-point", lang),
    )  # fmt: skip


def plot_voltages(result: Any, robot: int = 0, lang: str | None = None) -> Figure:
    """Motor voltages (commanded and applied), battery voltage, and PWM counts.

    Parameters
    ----------
    result : SimResult
        The run.
    robot : int
        Robot index.
    lang : {"en", "fr"}, optional
        Language of the labels.
    """
    fig, (ax_v, ax_p) = _new_figure(2)
    for side, colour in (("RD", "tab:blue"), ("RG", "tab:orange")):
        name = _t("right", lang) if side == "RD" else _t("left", lang)
        ax_v.plot(
            result.t,
            _sig(result, f"V_{side}", robot),
            color=colour,
            label=f"V_{side} {_t('applied', lang)} ({name})",
        )
        cmd = _opt(result, f"V_{side}_cmd", robot)
        if cmd is not None:
            ax_v.plot(
                result.t,
                cmd,
                ":",
                color=colour,
                label=f"V_{side} {_t('command', lang)}",
            )
        pwm = _opt(result, f"pwm_{side}", robot)
        if pwm is not None:
            ax_p.plot(result.t, pwm, color=colour, label=f"{_t('PWM', lang)} {name}")
    batt = _opt(result, "V_batt", robot)
    if batt is not None:
        ax_v.plot(result.t, batt, "k-", linewidth=0.8, alpha=0.6, label=_t("battery", lang))
    ax_p.axhline(PWM_FULL_SCALE, color="grey", linewidth=0.8)
    ax_p.axhline(-PWM_FULL_SCALE, color="grey", linewidth=0.8)
    ax_v.set_ylabel(_t("voltage (V)", lang))
    ax_p.set_ylabel(_t("PWM (counts, +-{PWM_FULL_SCALE})", lang, PWM_FULL_SCALE=PWM_FULL_SCALE))
    ax_v.set_title(_t("Motor voltages and PWM", lang))
    for ax in (ax_v, ax_p):
        _mark_events(ax, result, robot, lang)
    _finish([ax_v, ax_p], lang)
    return fig


def plot_path(result: Any, robot: int = 0, lang: str | None = None, marks: int = 12) -> Figure:
    """Top view of the path ``(x_m, y_m)`` with heading arrows and the events.

    ``x`` points along the initial heading, ``y`` to the left (``psi > 0`` turns left,
    counter-clockwise on the plot). ``marks`` heading arrows are spread evenly in time.

    Parameters
    ----------
    result : SimResult
        The run.
    robot : int
        Robot index.
    lang : {"en", "fr"}, optional
        Language of the labels.
    marks : int
        Number of heading marks along the path.
    """
    fig = Figure(figsize=(5.5, 5.0), layout="constrained")
    ax = fig.add_subplot(1, 1, 1)
    x, y, psi = (_sig(result, n, robot) for n in ("x_m", "y_m", "psi"))
    ax.plot(x, y, color="tab:blue", label=_t("path", lang))
    span = max(float(np.ptp(x)), float(np.ptp(y)), 0.1)
    idx = np.linspace(0, len(x) - 1, min(marks, len(x))).astype(int)
    ax.quiver(
        x[idx],
        y[idx],
        np.cos(psi[idx]),
        np.sin(psi[idx]),
        angles="xy",
        scale_units="xy",
        scale=10.0 / span,
        width=0.006,
        headwidth=4,
        color="tab:blue",
        alpha=0.7,
        label=_t("heading", lang),
    )
    for ev in result.events:
        if ev.robot != robot or ev.name not in EVENT_STYLE:
            continue
        k = int(np.clip(np.searchsorted(result.t, ev.t), 0, len(x) - 1))
        colour, text = EVENT_STYLE[ev.name]
        ax.plot(x[k], y[k], "o", color=colour, markersize=7, label=text.text(lang))
    ax.plot(x[-1], y[-1], "s", color="k", markersize=5, label=_t("end", lang))
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel(_t("y (m, left)", lang))
    ax.set_title(_t("Path seen from above", lang))
    ax.grid(True, alpha=0.3)
    handles, labels = ax.get_legend_handles_labels()
    unique = dict(zip(labels, handles, strict=True))
    ax.legend(unique.values(), unique.keys(), loc="best", fontsize="small")
    return fig


@dataclass(frozen=True)
class FigureSpec:
    """One report figure: file key, plotting function, caption.

    Attributes
    ----------
    key : str
        File name stem (``tilt`` -> ``tilt.png``).
    plot : callable
        ``plot(result, robot, lang) -> Figure``.
    caption_text : LazyText
        The caption (a catalogue message).
    """

    key: str
    plot: Callable[..., Figure]
    caption_text: LazyText

    def caption(self, lang: str | None = None) -> str:
        """The caption in ``lang``.

        Parameters
        ----------
        lang : {"en", "fr"}, optional
            Language (default the current one).
        """
        return self.caption_text.text(lang)


#: The report's figures, in order.
FIGURES: tuple[FigureSpec, ...] = (
    FigureSpec(
        "tilt",
        plot_tilt,
        _lt("Tilt: true (model) and estimated by the complementary filter."),
    ),
    FigureSpec(
        "speed",
        plot_speed,
        _lt("Longitudinal speed: true, measured by the encoders, and the set-point."),
    ),
    FigureSpec(
        "yaw_rate",
        plot_yaw_rate,
        _lt("Yaw rate: true, measured, and the set-point."),
    ),
    FigureSpec(
        "voltages",
        plot_voltages,
        _lt("Motor voltages (command and applied), battery, and PWM."),
    ),
    FigureSpec(
        "path",
        plot_path,
        _lt("Path seen from above, with the heading and the events."),
    ),
)


#: What :meth:`SimResult.plot` shows when no signal is named.
DEFAULT_SIGNALS = ("theta", "v_m", "xi", "V_RD", "V_RG")
#: Most robots drawn on one axis (a batch of thousands would hide everything).
MAX_LINES = 20


def plot_signals(result: Any, signals: Any = None, robot: int | None = None,
                 lang: str | None = None) -> Figure:  # fmt: skip
    """Any signals of a result against time, one axis each, in their recorded units.

    Parameters
    ----------
    result : SimResult
        The run.
    signals : str or list of str, optional
        Signal names (default :data:`DEFAULT_SIGNALS`).
    robot : int, optional
        One robot; default every robot (at most :data:`MAX_LINES` lines per axis).
    lang : {"en", "fr"}, optional
        Language of the labels.

    Returns
    -------
    matplotlib.figure.Figure
        One axis per signal, events of the first robot drawn marked.

    Raises
    ------
    GeerosInputError
        An unknown signal name or robot index.

    Examples
    --------
    >>> from geeros.sim.engine import SimConfig, simulate
    >>> fig = plot_signals(simulate(SimConfig(duration=0.2, n=2)), ["theta", "V_RD"])
    >>> [ax.get_ylabel() for ax in fig.axes]
    ['theta (rad)', 'V_RD (V)']
    """
    from geeros.errors import GeerosInputError

    names = result._check_signals(DEFAULT_SIGNALS if signals is None else signals)
    if robot is not None and not -result.n <= robot < result.n:
        raise GeerosInputError(
            _t("robot {robot} out of range for a batch of {n}", lang, robot=robot, n=result.n)
        )  # fmt: skip
    robots = list(range(min(result.n, MAX_LINES))) if robot is None else [robot % result.n]
    fig, axes = _new_figure(len(names))
    for ax, name in zip(axes, names, strict=True):
        data = np.asarray(result.signals[name])
        for i in robots:
            label = _t("robot {i}", lang, i=i) if len(robots) > 1 else None
            ax.plot(result.t, data[:, i], linewidth=1.0, label=label)
        ax.set_ylabel(f"{name} ({result.units.get(name, '')})")
        _mark_events(ax, result, robots[0], lang)
        ax.grid(True, alpha=0.3)
        if ax.get_legend_handles_labels()[0] and len(robots) <= 5:
            ax.legend(loc="best", fontsize="small")
    axes[-1].set_xlabel(_t("time (s)", lang))
    return fig
