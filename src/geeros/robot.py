"""The Geeros robot's specification: every fact about the robot and its program, once.

Everything the simulator, the twin, the compiled loop and the cockpit must agree on is
defined here and read from here: the constants of the robot's program ``Geeros.py`` v3.1
(its own ``R``, ``W``, ``pi``, encoder counts, period, filter constant, fall threshold, PWM
full scale, battery floor), the periods and timeouts of its protocol, the IMU's full
scales and resolutions, the stock gains and the remote multipliers with their ``/ws``
keys, and the unit and sign conventions between the dashboard, the program and the model
(``docs/architecture.md``, *Conventions*). Sources: the maker's Geeros.py v3.1 and
mpu9250.py (``docs/program.md`` lists the program's rules), the InvenSense MPU-9250 product
specification rev. 1.1 (registers).

Two files are generated from it, never edited by hand (``python -m geeros.robot``
rewrites them, ``--check`` fails when they are stale; ``tests/test_robot_spec.py`` runs the
check):

* ``sim/_fastloop_spec.h``: the constants and the three structures of the compiled loop
  (``sim/_fastloop.c``): the two it is called with and one robot's state between ticks,
  fixed-width integers (``int64_t``) on both sides; :mod:`geeros.sim.fast` builds its
  ctypes mirror from :data:`FAST_CONFIG_FIELDS`, :data:`FAST_ARRAYS_FIELDS` and
  :data:`FAST_STATE_FIELDS`, the same description;
* ``web/src/spec.generated.ts``: what the cockpit needs (multiplier names, periods,
  timeout, limits, unit factors, the program's yaw sign).

Conventions (the model's are those of :mod:`geeros.model.numeric`: m/s, rad/s, ``xi > 0``
turning left). The dashboard (MyViz) and the ``/ws`` protocol speak cm/s and deg/s in the
program's yaw sign (``> 0`` turning right: ``ximes = -(omegaDroit - omegaGauche) R / W``);
the cockpit's ``/twin`` channel speaks m/s, rad/s in the model's sign and its drive message
cm/s and deg/s in the model's sign.

>>> speed_from_dashboard(30.0), round(yaw_rate_from_dashboard(90.0), 4)
(0.3, -1.5708)
>>> round(yaw_rate_to_dashboard(yaw_rate_from_dashboard(45.0)), 12)
45.0
>>> MULTIPLIER_KEYS["Kp2"]
'Kp2ref'
"""

from __future__ import annotations

import argparse
import math
import sys
from collections.abc import Sequence
from pathlib import Path
from typing import Final

# ---------------------------------------------------------------- the program (Geeros.py)

#: Control period of the program, s (``dt = 0.01``).
CONTROL_PERIOD_S: Final = 0.01
#: Wheel radius the program uses, m (``R = 0.045``).
PROGRAM_R_M: Final = 0.045
#: Track width the program uses, m (``W = 0.14``).
PROGRAM_W_M: Final = 0.14
#: The program's pi (``3.141592``).
PROGRAM_PI: Final = 3.141592
#: Encoder counts per wheel revolution the program assumes (``1632 / 2``).
COUNTS_PER_REV: Final = 816
#: Time constant of the program's complementary filter, s (``tau = 1``).
FILTER_TAU_S: Final = 1.0
#: Stop-on-fall threshold, g (``abs(thetames) < 1.`` keeps ``en = 1``).
FALL_THRESHOLD_G: Final = 1.0
#: The program's gravity in its start test, ``ax = -accel['y'] * 9.81`` (m/s^2).
START_GRAVITY: Final = 9.81
#: ``signe_ax`` at power-on (``setup()``: a robot leaning forward starts at once).
SIGNE_AX_POWER_ON: Final = -1.0
#: PWM full scale of the motor board, counts (``int(400 * V / V_batt)``, +-400).
PWM_FULL_SCALE: Final = 400
#: Lowest battery voltage the program's PWM computation uses, V.
BATTERY_FLOOR_V: Final = 6.4
#: Battery voltage of a charged 2S LiPo, V (the simulator's default).
BATTERY_DEFAULT_V: Final = 7.4
#: Time between the program's battery reads, s (``decimLectureTension = 6000``: every
#: 6001 periods).
BATTERY_READ_PERIOD_S: Final = 60.01
#: The motors' rating, V: ``umax`` of the lab programs' 6 V clip; Geeros.py does not use it.
UMAX_V: Final = 6.0
#: Length of the program's speed window, periods (``Nmoy = 10``).
SPEED_WINDOW: Final = 10

# ---------------------------------------------------------------- protocol periods

#: The robot sends its ``/ws`` frames, and MyViz its set-points, every 100 ms.
WS_SEND_PERIOD_S: Final = 0.1
#: Set-points fall to zero after this long without a received command, s.
COMMAND_TIMEOUT_S: Final = 2.0

# ---------------------------------------------------------------- IMU (MPU-9250)

#: Register width, bits: readings are signed 16-bit integers.
IMU_REGISTER_BITS: Final = 16
#: Largest register magnitude, ``2 ** 15`` (registers hold -32768 .. 32767).
IMU_REGISTER_SCALE: Final = 32768
#: Accelerometer full scale, g (``ACCEL_FS_SEL`` = +-2 g).
ACCEL_FULL_SCALE_G: Final = 2.0
#: Gyro full scale, deg/s (``GYRO_FS_SEL`` = +-250 deg/s).
GYRO_FULL_SCALE_DPS: Final = 250.0
#: ``mpu9250.py`` rounds accelerations to 3 decimals, g.
ACCEL_ROUNDING_G: Final = 0.001
#: Decimals of that rounding.
ACCEL_ROUNDING_DECIMALS: Final = 3

# ---------------------------------------------------------------- gains

#: The stock gains of Geeros.py v3.1 (its PI blocks).
STOCK_GAINS: Final[dict[str, float]] = {
    "Kpvx": -15.3,
    "Kivx": -6.8,
    "Kpomega": -1.87,
    "Kiomega": -23.3,
    "Kpxi": 0.0,
    "Kixi": 2.14,
}
#: The program's PI-form gain names, in the order the compiled loop reads them.
GAIN_NAMES: Final = ("Kpvx", "Kivx", "Kpomega", "Kiomega", "Kpxi", "Kixi")
#: The stock law as state feedback (``docs/architecture.md``):
#: ``K_b = [Kiomega, Kpvx, Kpomega, Kivx]`` on ``[theta, v_m, omega, eta_v]``.
STOCK_K_B: Final = (
    STOCK_GAINS["Kiomega"],
    STOCK_GAINS["Kpvx"],
    STOCK_GAINS["Kpomega"],
    STOCK_GAINS["Kivx"],
)
#: ``K_y = [Kpxi, Kixi]`` on ``[xi, eta_xi]``.
STOCK_K_Y: Final = (STOCK_GAINS["Kpxi"], STOCK_GAINS["Kixi"])
#: The remote gain multipliers (speed P and I, yaw P and I) and the ``/ws`` key setting each.
MULTIPLIER_KEYS: Final[dict[str, str]] = {
    "Kp2": "Kp2ref",
    "Ki2": "Ki2ref",
    "Kpxi2": "Kpxi2ref",
    "Kixi2": "Kixi2ref",
}
#: The multiplier names, in order.
MULTIPLIERS: Final = tuple(MULTIPLIER_KEYS)

# ---------------------------------------------------------------- limits of the commands

#: ``/ws`` set-points: refused beyond the sanity range, clipped to the limit (cm/s, deg/s).
VREF_SANITY_CMPS: Final = 1000.0
XIREF_SANITY_DEGPS: Final = 3600.0
VREF_LIMIT_CMPS: Final = 50.0
XIREF_LIMIT_DEGPS: Final = 360.0
#: ``/ws`` gain multipliers accepted (the robot's own range).
WS_GAIN_RANGE: Final = (0.0, 100.0)
#: ``/twin`` gain multipliers accepted (the cockpit's sliders).
TWIN_GAIN_RANGE: Final = (0.0, 5.0)
#: ``/twin`` push force, N, and duration, s.
PUSH_FORCE_RANGE_N: Final = (0.0, 20.0)
PUSH_DURATION_RANGE_S: Final = (0.0, 1.0)

# ---------------------------------------------------------------- units and signs

#: m/s per cm/s (the dashboard's speed unit), and cm/s per m/s.
M_PER_CM: Final = 0.01
CM_PER_M: Final = 100.0
#: The program's yaw sign relative to the model's (``xi_prog = -xi``).
PROGRAM_YAW_SIGN: Final = -1.0
#: Model yaw rate (rad/s, > 0 left) per dashboard yaw rate (deg/s, the program's sign).
DASHBOARD_YAW_SCALE: Final = PROGRAM_YAW_SIGN * math.pi / 180.0
#: Dashboard yaw rate (deg/s, the program's sign) per model yaw rate (rad/s).
DASHBOARD_YAW_PER_RADPS: Final = PROGRAM_YAW_SIGN * 180.0 / math.pi


def speed_from_dashboard(cmps: float) -> float:
    """Model speed, m/s, from the dashboard's cm/s."""
    return cmps * M_PER_CM


def speed_to_dashboard(mps: float) -> float:
    """Dashboard speed, cm/s, from the model's m/s."""
    return mps * CM_PER_M


def yaw_rate_from_program(xi_prog: float) -> float:
    """Model yaw rate (``> 0`` left) from the program's (``> 0`` right), same unit."""
    return PROGRAM_YAW_SIGN * xi_prog


def yaw_rate_to_program(xi: float) -> float:
    """The program's yaw rate (``> 0`` right) from the model's (``> 0`` left), same unit."""
    return PROGRAM_YAW_SIGN * xi


def yaw_rate_from_dashboard(degps: float) -> float:
    """Model yaw rate, rad/s, ``> 0`` left, from the dashboard's deg/s in the program's sign."""
    return degps * DASHBOARD_YAW_SCALE


def yaw_rate_to_dashboard(radps: float) -> float:
    """Dashboard yaw rate, deg/s in the program's sign, from the model's rad/s."""
    return radps * DASHBOARD_YAW_PER_RADPS


# ---------------------------------------------------------------- the compiled loop's ABI

#: Field kinds of the compiled loop's structures: C type and ctypes name.
FIELD_TYPES: Final[dict[str, tuple[str, str]]] = {
    "int": ("int64_t", "c_int64"),
    "u64": ("uint64_t", "c_uint64"),
    "real": ("double", "c_double"),
    "ptr": ("const double *", "c_void_p"),
    "iptr": ("const int64_t *", "c_void_p"),
    "uptr": ("const uint64_t *", "c_void_p"),
    "out": ("double *", "c_void_p"),
    "iout": ("int64_t *", "c_void_p"),
    "progress": ("void (*{name})(int64_t done, int64_t total)", "progress"),
    # fixed-size arrays inside the per-robot state (C "double name[16]", ctypes c_double * 16)
    "x16": ("double {name}[16]", "x16"),
    "r2": ("double {name}[2]", "r2"),
    "r3": ("double {name}[3]", "r3"),
    "sig": ("double {name}[GEEROS_N_SIGNALS]", "sig"),
}


def _fields(kind: str, names: str, note: str = "") -> list[tuple[str, str, str]]:
    return [(name, kind, note if i == 0 else "") for i, name in enumerate(names.split())]


#: ``geeros_fast_config``: sizes, switches and constants of one call (name, kind, comment).
FAST_CONFIG_FIELDS: Final = (
    *_fields("int", "n nx ticks nsub", "robots, states, ticks, physics steps per tick"),
    *_fields("int", "variant", "0 rigid, 1 inductance"),
    *_fields("int", "equations", "0 exact, 1 the seed's"),
    *_fields("int", "i_R i_W i_a i_g n_p", "parameter indices (PARAMETER_NAMES)"),
    *_fields("real", "T h delay", "period, physics step, delay, s"),
    *_fields("int", "jitter", "1: the program wakes late, e = jitter_s * u (noise stream)"),
    *_fields("real", "jitter_s", "s"),
    *_fields("u64", "seed", "noise streams: key (seed, robot id), sim/_philox.h"),
    *_fields(
        "int", "ideal enc_quant speed_window window enc_rel accel_contam lowpass quant", "sensors"
    ),
    *_fields("int", "fixed_h_imu accel_round"),
    *_fields("int", "substeps imu_timed astar_timed reg_period", "sensors between ticks"),
    *_fields("real", "alpha_h accel_range"),
    *_fields("real", "h_imu cpr spd_factor sd_acc sd_gyro alpha lsb_acc lsb_gyro"),
    *_fields("int", "start_mode", "program: 0 immediate, 1 lift, 2 command"),
    *_fields("int", "controller", "0 stock, 1 state feedback"),
    *_fields("real", "tau fall_threshold fall_angle"),
    *_fields("real", "R_p W_p start_gravity signe_power_on", "the program's own constants"),
    *_fields("int", "limit pwm", "actuators"),
    *_fields("real", "v_limit v_batt v_batt_floor discharge"),
    *_fields("real", "battery_read", "s between the program's battery reads, 0: every tick"),
    *_fields("int", "n_push n_load", "disturbances"),
    *_fields("int", "threads", "batch driver: worker threads"),
    *_fields(
        "int",
        "n_rec_signals rec_every n_rec_samples n_rec_robots",
        "recording: chosen signals, every rec_every ticks, chosen robots",
    ),
    *_fields("real", "settle_threshold", "metrics: |theta| for settling, rad"),
    *_fields("real", "t_disturb", "last push or payload event, s (-inf: none)"),
    *_fields("real", "sat_limit", "command limit for the saturation time, V (inf: none)"),
    *_fields("int", "received_refs", "1: set-points received, a robot starting uses 0 then"),
)

#: Signals the compiled loop can record after the states, in its order (the engine's).
FAST_SIGNALS: Final = (
    "thetames", "gyro", "omega_RD", "omega_RG", "vx_meas", "xi_meas", "theta_est", "dt2",
    "V_RD_cmd", "V_RG_cmd", "V_RD", "V_RG", "pwm_RD", "pwm_RG", "V_batt", "vxref", "xiref",
    "running",
)  # fmt: skip

#: What the compiled loop reduces per robot as it runs (``metrics`` columns, in order);
#: :meth:`geeros.sim.result.SimResult.metrics` turns them into the metrics.
FAST_METRICS: Final = (
    "max_tilt",  # largest |theta| since the first start (or t = 0 without one), rad
    "t0",  # time of the first start, s (0 without one)
    "t_ref",  # max(t0, t_disturb), s
    "last_late",  # last t >= t_ref with |theta| > settle_threshold, s (NaN: none)
    "speed_sq",  # sum over running ticks of (v_m - vxref)^2, in tick order
    "yaw_sq",  # sum over running ticks of (xi - xiref)^2, in tick order
    "run_count",  # running ticks
    "peak_voltage",  # largest |V_RD|, |V_RG| applied, V
    "sat_count",  # running ticks with a command at sat_limit or the PWM at full scale
    "fall_time",  # time of the first fall event, s (NaN: none)
    "final_x",  # x_m, y_m at the last tick, m
    "final_y",
)

#: ``geeros_fast_arrays``: the NumPy buffers of one call (name, kind, comment).
FAST_ARRAYS_FIELDS: Final = (
    ("x0", "ptr", "(n, nx) initial states"),
    ("p_stage", "ptr", "(n_load + 1, n, n_p): parameters after j payloads"),
    ("load_k_on", "iptr", "(n_load,) first tick at which payload j is on"),
    ("load_k_torque", "iptr", "(n_load,) first tick at which its torque counts"),
    ("load_mass", "ptr", "(n_load, n) kg"),
    ("load_offset", "ptr", "(n_load,) m"),
    ("push_frac", "ptr", "(n_push, ticks) fraction of each period pushed"),
    ("push_sign", "ptr", "(n_push,) +1 forward, -1 back"),
    ("push_force", "ptr", "(n_push, n) N"),
    ("push_height", "ptr", "(n_push,) m, NaN: the body height a"),
    ("push_lateral", "ptr", "(n_push,) m"),
    ("robot_ids", "uptr", "(n,) the robots' noise streams"),
    ("bias", "ptr", "(n,) gyro bias, rad/s"),
    ("offset", "ptr", "(n,) accelerometer zero-g offset, g"),
    ("reg_phase", "iptr", "(n,) physics step (mod reg_period) of the IMU latch"),
    ("astar_sub", "iptr", "(n,) physics step of the period the A-Star samples at"),
    ("vxref", "ptr", "(ticks,) m/s"),
    ("xiref", "ptr", "(ticks,) rad/s"),
    ("gains", "ptr", "(n, 6) stock: GAIN_NAMES; state feedback: K_b[0..3] K_y[0..1]"),
    ("mult", "ptr", "(n, 4) MULTIPLIERS"),
    ("rec_signal", "iptr", "(n_rec_signals,) recorded: index in states then FAST_SIGNALS"),
    ("rec_slot", "iptr", "(n,) column of robot r in the recording, -1: not recorded"),
    ("signals", "out", "(n_rec_signals, n_rec_samples, n_rec_robots) output"),
    ("metrics", "out", "(n, GEEROS_N_METRICS) output: FAST_METRICS"),
    ("events", "iout", "(n, capacity, 2) output per robot: tick, code"),
    ("n_events", "iout", "(n,) output: events of each robot (may exceed capacity)"),
    ("capacity", "int", "events room per robot"),
    ("status", "iout", "(n,) output: 0 ok, 1 fell, 2 diverged"),
    ("progress", "progress", "optional: called every progress_every robots"),
    ("progress_every", "int", ""),
)

#: ``geeros_fast_state``: one robot's state between ticks of the compiled loop (what was
#: ``run_robot``'s locals), shared by the batch driver and the per-tick step driver; the
#: encoder window is a separate ``(window + 1) x 2`` buffer per robot. The "tick" fields
#: are the last tick's intermediate values, passed from one phase to the next (sense ->
#: act -> integrate -> check); ``sig`` holds the tick's signals in FAST_SIGNALS order.
FAST_STATE_FIELDS: Final = (
    ("x", "x16", "plant state (nx used)"),
    ("u", "r2", "voltages applied in the previous period (the latency's), V"),
    ("w", "r3", "tick: disturbance forces Q_theta_m, Q_theta, Q_psi"),
    ("sig", "sig", "tick: FAST_SIGNALS"),
    *_fields("int", "k", "next tick"),
    *_fields("int", "stage", "payload stages on (parameters p_stage[stage])"),
    *_fields("int", "running frozen status n_events", "program; 0 ok, 1 fell, 2 diverged"),
    *_fields("int", "pending fallen", "program: a start asked (lift), stopped by a fall"),
    *_fields("int", "fallen_tick", "tick: fallen or fell as the tick's signals were taken"),
    *_fields("real", "signe_ax theta_est I1 I2", "program: I_v, I_xi or eta_v, eta_xi"),
    *_fields("real", "e_prev e dt2", "timing: wake-up lateness"),
    *_fields("int", "have_start have_hist k_hist", "sensors"),
    *_fields("real", "fa fg ra rg na ng aD aG", "IMU filter, latch, noise; A-Star counts"),
    *_fields("int", "started fell", "tick: the program's events"),
    *_fields("int", "sensed", "1: this tick is measured (sense done, act to come)"),
    *_fields("real", "law_vxref law_xiref", "tick: the set-points the law uses"),
    *_fields("real", "mt t0 t_ref last_late speed_sq yaw_sq peak fall_time", "metrics"),
    *_fields("int", "have_t0 run_count sat_count"),
)

# ---------------------------------------------------------------- generation

ROOT = Path(__file__).resolve().parent
#: Where the generated files go: the C header beside the loop, the TypeScript in web/src.
C_HEADER = ROOT / "sim" / "_fastloop_spec.h"
TS_MODULE = ROOT.parents[1] / "web" / "src" / "spec.generated.ts"
#: The lab programs' tables for the cockpit (from :mod:`geeros.robot_programs`).
TS_PROGRAMS = ROOT.parents[1] / "web" / "src" / "programs.generated.ts"

_BANNER = "Generated by `python -m geeros.robot` from src/geeros/robot.py: do not edit."


def _c_float(x: float) -> str:
    text = repr(float(x))
    return text if ("." in text or "e" in text) else text + ".0"


def _c_struct(name: str, fields: Sequence[tuple[str, str, str]]) -> list[str]:
    lines = ["typedef struct {"]
    for field, kind, note in fields:
        ctype = FIELD_TYPES[kind][0]
        if "{name}" in ctype:
            decl = ctype.format(name=field)
        else:
            decl = f"{ctype}{field}" if ctype.endswith("*") else f"{ctype} {field}"
        lines.append(f"    {decl};" + (f" /* {note} */" if note else ""))
    lines.append(f"}} {name};")
    return lines


def render_c_header() -> str:
    """The text of ``sim/_fastloop_spec.h``."""
    constants = {
        "GEEROS_PWM_FULL_SCALE": _c_float(PWM_FULL_SCALE),
        "GEEROS_REGISTER_MIN": _c_float(-IMU_REGISTER_SCALE),
        "GEEROS_REGISTER_MAX": _c_float(IMU_REGISTER_SCALE - 1),
        "GEEROS_ACCEL_ROUNDING": _c_float(10**ACCEL_ROUNDING_DECIMALS),
        "GEEROS_N_GAINS": str(len(GAIN_NAMES)),
        "GEEROS_N_MULTIPLIERS": str(len(MULTIPLIERS)),
        "GEEROS_N_SIGNALS": str(len(FAST_SIGNALS)),
        "GEEROS_N_METRICS": str(len(FAST_METRICS)),
    }
    signals = ", ".join(f"SIG_{name.upper()}" for name in FAST_SIGNALS)
    metrics = ", ".join(f"MET_{name.upper()}" for name in FAST_METRICS)
    lines = [
        f"/* {_BANNER} */",
        "#ifndef GEEROS_FASTLOOP_SPEC_H",
        "#define GEEROS_FASTLOOP_SPEC_H",
        "",
        "#include <stdint.h>",
        "",
        *(f"#define {k} {v}" for k, v in constants.items()),
        "",
        "/* FAST_SIGNALS and FAST_METRICS, in order */",
        f"enum {{ {signals} }};",
        f"enum {{ {metrics} }};",
        "",
        *_c_struct("geeros_fast_config", FAST_CONFIG_FIELDS),
        "",
        *_c_struct("geeros_fast_arrays", FAST_ARRAYS_FIELDS),
        "",
        *_c_struct("geeros_fast_state", FAST_STATE_FIELDS),
        "",
        "#endif",
        "",
    ]
    return "\n".join(lines)


def _ts(value: object) -> str:
    if isinstance(value, tuple):
        return "[" + ", ".join(_ts(v) for v in value) + "] as const"
    if isinstance(value, dict):
        body = ", ".join(f"{k}: {_ts(v)}" for k, v in value.items())
        return "{ " + body + " } as const"
    if isinstance(value, str):
        return f"'{value}'"
    if isinstance(value, float) and value.is_integer():
        return str(int(value))
    return repr(value)


def render_typescript() -> str:
    """The text of ``web/src/spec.generated.ts``."""
    items = [
        ("The remote gain multipliers.", "MULTIPLIERS", MULTIPLIERS),
        ("The /ws key setting each multiplier.", "MULTIPLIER_KEYS", MULTIPLIER_KEYS),
        ("Control period of the program, s.", "CONTROL_PERIOD_S", CONTROL_PERIOD_S),
        (
            "Set-points are (re)sent every this many ms, as MyViz does.",
            "WS_SEND_PERIOD_MS",
            round(WS_SEND_PERIOD_S * 1000),
        ),
        (
            "Set-points fall to zero after this long without a command, s.",
            "COMMAND_TIMEOUT_S",
            COMMAND_TIMEOUT_S,
        ),
        ("Drive set-point limits: speed, cm/s.", "VREF_LIMIT_CMPS", VREF_LIMIT_CMPS),
        ("Drive set-point limits: yaw rate, deg/s.", "XIREF_LIMIT_DEGPS", XIREF_LIMIT_DEGPS),
        ("Gain multipliers accepted on /twin.", "TWIN_GAIN_RANGE", TWIN_GAIN_RANGE),
        ("Push force accepted on /twin, N.", "PUSH_FORCE_RANGE_N", PUSH_FORCE_RANGE_N),
        ("Push duration accepted on /twin, s.", "PUSH_DURATION_RANGE_S", PUSH_DURATION_RANGE_S),
        ("m/s per cm/s.", "M_PER_CM", M_PER_CM),
        ("cm/s per m/s.", "CM_PER_M", CM_PER_M),
        (
            "The program's yaw sign relative to the model's (xi_prog = -xi).",
            "PROGRAM_YAW_SIGN",
            PROGRAM_YAW_SIGN,
        ),
        ("PWM full scale of the motor board, counts.", "PWM_FULL_SCALE", PWM_FULL_SCALE),
    ]
    lines = [f"// {_BANNER}", ""]
    for doc, name, value in items:
        lines += [f"/** {doc} */", f"export const {name} = {_ts(value)};"]
    lines += ["", "export type MultiplierName = (typeof MULTIPLIERS)[number];", ""]
    return "\n".join(lines)


def generated() -> dict[Path, str]:
    """Every generated file and its expected text."""
    from geeros import robot_programs

    return {
        C_HEADER: render_c_header(),
        TS_MODULE: render_typescript(),
        TS_PROGRAMS: robot_programs.render_typescript(),
    }


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m geeros.robot [--check]``: write (or check) the generated files."""
    parser = argparse.ArgumentParser(prog="python -m geeros.robot", description=__doc__)
    parser.add_argument(
        "--check",
        action="store_true",
        help="exit 1 if a committed file differs from what would be written",
    )
    args = parser.parse_args(argv)
    from geeros.fileio import write_text_atomic

    stale = []
    for path, text in generated().items():
        current = path.read_text() if path.exists() else None
        if current == text:
            continue
        if args.check:
            stale.append(path)
        else:
            write_text_atomic(path, text)
            print(f"wrote {path}")
    for path in stale:
        print(f"stale: {path} (run python -m geeros.robot)", file=sys.stderr)
    return 1 if stale else 0


if __name__ == "__main__":
    sys.exit(main())
