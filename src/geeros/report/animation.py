"""Animation of a simulated run: the robot seen from the side and from above, as a GIF.

Side view: the wheel (radius ``R``) rolls along the distance ``s = R theta_m`` (``theta_m``
the mean wheel angle, so ``ds/dt = v_m``), with a spoke turning with it; the body is a
rectangle from the axle to the height ``a``, tilted by ``theta`` (> 0 forward, towards +s).
Top view: the path so far, the track of width ``W`` with its two wheels, and the heading.
Text is limited to symbols and units so one animation serves both report languages.

Frames are taken every ``1/fps`` s of simulated time (at most ``max_frames``, evenly
spread) and drawn on an Agg canvas by blitting: the axes are drawn once, each frame redraws
only the robot. The frames are encoded by Pillow, as matplotlib's ``PillowWriter`` does,
but without its full redraw per frame (which spends most of its time laying out tick
labels): a 15 s run at 12 frames per second, 181 frames, takes a couple of seconds.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Polygon
from PIL import Image

from geeros.errors import GeerosInputError
from geeros.fileio import atomic_write
from geeros.i18n import _t

#: Drawn thickness of the body in the side view (m); the model has no such parameter.
BODY_DEPTH = 0.05


def frame_indices(t: np.ndarray, fps: float, max_frames: int) -> np.ndarray:
    """Sample indices, one per ``1/fps`` s of simulated time, at most ``max_frames``.

    >>> frame_indices(np.arange(0, 1.0001, 0.01), fps=10, max_frames=100).tolist()
    [0, 10, 20, 30, 40, 50, 60, 70, 80, 90, 100]
    """
    if len(t) == 0:
        return np.zeros(0, dtype=int)
    duration = float(t[-1] - t[0])
    n = int(min(max_frames, max(1, round(duration * fps) + 1)))
    times = np.linspace(t[0], t[-1], n)
    return np.clip(np.searchsorted(t, times - 1e-9), 0, len(t) - 1)


def _param(result: Any, robot: int, name: str, default: float) -> float:
    params = getattr(result, "params", None) or []
    if not params:
        return default
    p = params[robot] if robot < len(params) else params[0]
    return float(getattr(p, name, default))


def write_animation(
    result: Any,
    path: str | os.PathLike[str],
    robot: int = 0,
    fps: float = 12.0,
    max_frames: int = 240,
    dpi: int = 72,
) -> Path:
    """Write the side-and-top animation of one robot as a GIF.

    Parameters
    ----------
    result : SimResult
        The run (signals ``theta``, ``theta_m``, ``x_m``, ``y_m``, ``psi``).
    path : path-like
        Output file, ``.gif``.
    robot : int
        Robot index in a batch.
    fps : float
        Frames per second of simulated time (and of playback: the GIF plays in real time).
    max_frames : int
        Upper bound on the number of frames (long runs are shown faster than real time).
    dpi : int
        Resolution (the figure is 8 x 3.5 inches).

    Returns
    -------
    Path
        The written file.

    Raises
    ------
    GeerosInputError
        If ``path`` does not end in ``.gif`` or ``fps`` / ``max_frames`` are not positive.
    """
    out = Path(path)
    if out.suffix.lower() != ".gif":
        raise GeerosInputError(_t("animation file must end in .gif, got {out!r}", out=str(out)))
    if not (fps > 0 and max_frames > 0):
        raise GeerosInputError(
            _t(
                "fps and max_frames must be positive, got {fps!r}, {max_frames!r}",
                fps=fps,
                max_frames=max_frames,
            )
        )
    R = _param(result, robot, "R", 0.045)
    a = _param(result, robot, "a", 0.1)
    W = _param(result, robot, "W", 0.17)
    sig = {
        n: np.asarray(result.signals[n])[:, robot]
        for n in ("theta", "theta_m", "x_m", "y_m", "psi")
    }
    t = np.asarray(result.t)
    s = R * sig["theta_m"]
    idx = frame_indices(t, fps, max_frames)
    playback_fps = fps if len(idx) < max_frames else len(idx) / max(float(t[-1] - t[0]), 1e-9)

    fig = Figure(figsize=(8.0, 3.5))
    canvas = FigureCanvasAgg(fig)
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.14, top=0.95, wspace=0.25)
    ax_side = fig.add_subplot(1, 2, 1)
    ax_top = fig.add_subplot(1, 2, 2)

    # Side view in coordinates that follow the robot (static axes, so frames can be blitted):
    # the ground's marks, every 5 cm, move backwards as the robot rolls forwards.
    half_side = max(0.25, 1.5 * a)
    ax_side.set_aspect("equal")
    ax_side.set_xlim(-half_side, half_side)
    ax_side.set_ylim(-0.03, a + 2 * R + 0.02)
    ax_side.set_xlabel("s - s(t) (m)")
    ax_side.set_ylabel("z (m)")
    ax_side.axhline(0.0, color="k", linewidth=1.0)
    (ground,) = ax_side.plot([], [], "k-", linewidth=1.0, animated=True)
    wheel = Circle((0.0, R), R, facecolor="0.85", edgecolor="k", animated=True)
    ax_side.add_patch(wheel)
    (spoke,) = ax_side.plot([], [], "k-", linewidth=1.5, animated=True)
    body = Polygon(
        np.zeros((4, 2)), closed=True, facecolor="tab:blue", alpha=0.7, edgecolor="k", animated=True
    )
    ax_side.add_patch(body)
    clock = ax_side.text(0.02, 0.95, "", transform=ax_side.transAxes, va="top", animated=True)

    # Top view: the whole path's extent, same span on both axes (equal aspect, fixed limits).
    x, y, psi = sig["x_m"], sig["y_m"], sig["psi"]
    half = max(float(np.ptp(x)), float(np.ptp(y))) / 2 + W + 0.05
    cx, cy = (float(np.min(x)) + float(np.max(x))) / 2, (float(np.min(y)) + float(np.max(y))) / 2
    ax_top.set_aspect("equal")
    ax_top.set_xlim(cx - half, cx + half)
    ax_top.set_ylim(cy - half, cy + half)
    ax_top.set_xlabel("x (m)")
    ax_top.set_ylabel("y (m)")
    ax_top.grid(True, alpha=0.3)
    (trail,) = ax_top.plot([], [], color="tab:blue", linewidth=1.0, animated=True)
    chassis = Polygon(
        np.zeros((4, 2)), closed=True, facecolor="tab:blue", alpha=0.5, edgecolor="k", animated=True
    )
    ax_top.add_patch(chassis)
    (wheels,) = ax_top.plot([], [], "k-", linewidth=3.0, animated=True)
    (heading,) = ax_top.plot([], [], "r-", linewidth=1.5, animated=True)
    moving = [
        (ax_side, (ground, wheel, spoke, body, clock)),
        (ax_top, (trail, chassis, wheels, heading)),
    ]

    # Blitting: the static background is drawn once; each frame redraws only the robot.
    fig.set_dpi(dpi)
    canvas.draw()
    background = canvas.copy_from_bbox(fig.bbox)
    size = canvas.get_width_height()
    frames: list[Image.Image] = []
    for k in idx:
        _draw_side(
            ground, wheel, spoke, body, s[k], sig["theta"][k], sig["theta_m"][k], R, a, half_side
        )
        clock.set_text(f"t = {t[k]:.2f} s")
        _draw_top(trail, chassis, wheels, heading, x[: k + 1], y[: k + 1], psi[k], W)
        canvas.restore_region(background)
        for ax, artists in moving:
            for artist in artists:
                ax.draw_artist(artist)
        rgba = Image.frombuffer("RGBA", size, bytes(canvas.buffer_rgba()), "raw", "RGBA", 0, 1)
        # One adaptive palette per frame, as matplotlib's PillowWriter lets Pillow do.
        frames.append(rgba.convert("RGB").quantize(colors=64, method=Image.Quantize.MEDIANCUT))
    # The temporary name keeps the .gif suffix: Pillow picks the format by it.
    return atomic_write(
        out,
        lambda tmp: frames[0].save(
            tmp,
            save_all=True,
            append_images=frames[1:],
            loop=0,
            duration=round(1000.0 / playback_fps),
        ),
    )


class SideView:
    """The side view of the animation, one frame at a time, as RGB arrays.

    What :mod:`geeros.gym` renders (``render_mode="rgb_array"``): the same drawing as
    :func:`write_animation`'s left panel (:func:`_draw_side`), on its own Agg canvas.

    Parameters
    ----------
    R, a : float
        Wheel radius and body height drawn, m.
    size : tuple of int
        Width and height of the image, pixels.

    Examples
    --------
    >>> view = SideView(0.045, 0.1, size=(240, 200))
    >>> view.frame(s=0.0, theta=0.1, theta_m=0.0).shape
    (200, 240, 3)
    """

    def __init__(self, R: float, a: float, size: tuple[int, int] = (400, 300)) -> None:
        dpi = 100
        self.fig = Figure(figsize=(size[0] / dpi, size[1] / dpi), dpi=dpi)
        self.canvas = FigureCanvasAgg(self.fig)
        self.fig.subplots_adjust(left=0.02, right=0.98, bottom=0.02, top=0.98)
        ax = self.fig.add_subplot(1, 1, 1)
        self.R, self.a = R, a
        self.half = max(0.25, 1.5 * a)
        ax.set_aspect("equal")
        ax.set_xlim(-self.half, self.half)
        ax.set_ylim(-0.03, a + 2 * R + 0.02)
        ax.set_axis_off()
        ax.axhline(0.0, color="k", linewidth=1.0)
        (self.ground,) = ax.plot([], [], "k-", linewidth=1.0)
        self.wheel = Circle((0.0, R), R, facecolor="0.85", edgecolor="k")
        ax.add_patch(self.wheel)
        (self.spoke,) = ax.plot([], [], "k-", linewidth=1.5)
        self.body = Polygon(np.zeros((4, 2)), closed=True, facecolor="tab:blue", alpha=0.7,
                            edgecolor="k")  # fmt: skip
        ax.add_patch(self.body)

    def frame(self, s: float, theta: float, theta_m: float) -> np.ndarray:
        """The robot at distance ``s`` (m), tilt ``theta`` and wheel angle ``theta_m``
        (rad): an ``(height, width, 3)`` ``uint8`` image."""
        _draw_side(self.ground, self.wheel, self.spoke, self.body, s, theta, theta_m, self.R,
                   self.a, self.half)  # fmt: skip
        self.canvas.draw()
        return np.asarray(self.canvas.buffer_rgba())[:, :, :3].copy()


def _draw_side(
    ground: Any,
    wheel: Circle,
    spoke: Any,
    body: Polygon,
    s: float,
    theta: float,
    theta_m: float,
    R: float,
    a: float,
    half: float,
) -> None:
    # Robot-following frame: the axle at x = 0; ground marks at multiples of 5 cm of s.
    marks = np.arange(np.floor((s - half) / 0.05), np.ceil((s + half) / 0.05) + 1) * 0.05 - s
    gx = np.repeat(marks, 3)
    gy = np.tile([0.0, -0.015, np.nan], len(marks))
    ground.set_data(gx, gy)
    wheel.center = (0.0, R)
    # The wheel turns clockwise on the plot when rolling towards +s.
    spoke.set_data([0.0, R * np.sin(theta_m)], [R, R + R * np.cos(theta_m)])
    up = np.array([np.sin(theta), np.cos(theta)])
    side = np.array([np.cos(theta), -np.sin(theta)]) * BODY_DEPTH / 2
    axle = np.array([0.0, R])
    body.set_xy(np.array([axle - side, axle + side, axle + side + a * up, axle - side + a * up]))


def _draw_top(
    trail: Any,
    chassis: Polygon,
    wheels: Any,
    heading: Any,
    x: np.ndarray,
    y: np.ndarray,
    psi: float,
    W: float,
) -> None:
    trail.set_data(x, y)
    c = np.array([x[-1], y[-1]])
    fwd = np.array([np.cos(psi), np.sin(psi)])
    left = np.array([-np.sin(psi), np.cos(psi)])
    half_len = 0.4 * W
    chassis.set_xy(
        np.array(
            [
                c + half_len * fwd + W / 2 * left,
                c + half_len * fwd - W / 2 * left,
                c - half_len * fwd - W / 2 * left,
                c - half_len * fwd + W / 2 * left,
            ]
        )
    )
    r = 0.25 * W
    pts = [
        c + W / 2 * left - r * fwd,
        c + W / 2 * left + r * fwd,
        [np.nan, np.nan],
        c - W / 2 * left - r * fwd,
        c - W / 2 * left + r * fwd,
    ]
    arr = np.array(pts, dtype=float)
    wheels.set_data(arr[:, 0], arr[:, 1])
    tip = c + 1.2 * W * fwd
    heading.set_data([c[0], tip[0]], [c[1], tip[1]])
