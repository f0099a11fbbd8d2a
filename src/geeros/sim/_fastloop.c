/* The closed-loop engine in C: sensors, the robot's program, actuators, disturbances and
   the plant, for every tick and every robot of a batch in one call (the batch driver,
   geeros_fast_run: robots shared out among worker threads, pthreads).

   Why: the Python engine spends about 120 us of interpreter and NumPy overhead per 10 ms
   control tick, ten times the plant's RK4; this loop removes it (see geeros.sim.fast for
   the figures). It is a port of the Python engine, which stays the reference:
   tests/test_sim_fast.py checks that both give the same signals, events and status.

   Rules that make it bit-identical to the NumPy code (compiled with -ffp-contract=off):
   every expression is written in the same order of operations as its NumPy original
   (quoted next to it); quantisers use the same semantics: np.floor -> floor, np.round
   (half to even) -> nearbyint in the default rounding mode, np.trunc -> trunc, np.rint ->
   nearbyint, np.minimum/np.maximum -> comparisons that propagate NaN like NumPy's.
   The physics is not re-typed: the plant derivative, the IMU kinematics and RK4 are the
   generated functions of model/_kernels.c, linked into the same library.
   Every random number comes from the robot's own counter-based stream (_philox.h, keyed by
   the seed and the robot's id, block k for tick k), so a robot's run does not depend on
   the batch, the chunk, the thread that runs it or the order the robots are taken in.
   Results stream out: the metrics (FAST_METRICS) are reduced as the run goes, and only the
   chosen signals of the chosen robots are written, every rec_every ticks. */

#include <math.h>
#include <pthread.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "_fastloop_spec.h"
#include "_philox.h"

/* Generated kernels (model/_kernels.c): the exact model and the seed's equations, in this
   translation unit so that they inline. The period is integrated for a block of robots by
   their block functions (geeros_KERNEL_rk4_block: coefficients per lane, vectorised across
   lanes); the scalar right-hand side serves the sensors' per-robot IMU reading. Every lane
   gives the same numbers as the scalar kernels the Python engine calls (the kernels'
   contract, tests/test_kernel_block.py). */
#include "../model/_kernels.c"

typedef void (*loop_rhs_fn)(const double *, const double *, const double *, const double *,
                            double *);
/* Indexed by 2 * equations + variant. */
static const loop_rhs_fn RHS[4] = {geeros_rigid_rhs, geeros_inductance_rhs,
                                   geeros_seed_rigid_rhs, geeros_seed_inductance_rhs};

/* geeros_fast_config and geeros_fast_arrays, generated from geeros.robot (the ctypes
   mirror in geeros.sim.fast is built from the same description). */
enum { EV_START = 1, EV_FALL = 2, EV_DIVERGED = 3, EV_GROUND = 4 };
enum { ST_OK = 0, ST_FELL = 1, ST_DIVERGED = 2 };

/* np.minimum(np.maximum(v, lo), hi) with NumPy's NaN propagation. */
static double clip(double v, double lo, double hi) {
    double a = (v < lo) ? lo : v;
    return (a > hi) ? hi : a;
}

/* Python's max(a, b) of floats: the first unless the second is larger. */
static double pymax(double a, double b) { return (b > a) ? b : a; }

/* Sensors._static_acc: a body at rest, gravity alone, offset included. */
static double static_acc(const geeros_fast_config *c, double theta, double grav, double off) {
    const double acc = c->accel_contam ? -(-grav * sin(theta)) / grav : sin(theta);
    return acc + off;
}

/* Sensors._counts: encoder counts of the wheel angles (relative to the body). */
static void counts(const geeros_fast_config *c, const double *x, double R, double Wd,
                   double *cD, double *cG) {
    const double half = Wd / (2.0 * R) * x[2];
    const double rel = c->enc_rel ? x[4] : 0.0;
    *cD = (x[3] + half - rel) * c->cpr;
    *cG = (x[3] - half - rel) * c->cpr;
    if (c->enc_quant) {
        *cD = floor(*cD);
        *cG = floor(*cG);
    }
}

/* Sensors' raw IMU reading of state x: the body's acceleration (rhs and geeros_imu; at rest
   on the ground gravity alone) or, without contamination, sin(theta); gyro plus its bias. */
static void imu_reading(const geeros_fast_config *c, loop_rhs_fn rhs, const double *x,
                        const double *u, const double *w, const double *p, double h_imu,
                        double grav, double bias, int64_t frozen, double *imu, double *dx,
                        double *acc, double *gyro) {
    if (c->accel_contam) {
        if (frozen) {
            /* lying at rest: f_fwd = -g sin(theta), no rotation */
            imu[0] = -grav * sin(x[4]);
            imu[3] = 0.0;
        } else {
            rhs(x, u, w, p, dx);
            geeros_imu(x, dx, p, &h_imu, imu);
        }
        *acc = -imu[0] / grav;
        *gyro = imu[3] + bias;
    } else {
        *acc = sin(x[4]);
        *gyro = x[6] + bias;
    }
}

/* Sensors._registers: 16-bit registers, then mpu9250.py's round(y * ares, 3). */
static void registers(const geeros_fast_config *c, double *acc, double *gyro) {
    if (c->quant) {
        const double la = c->lsb_acc, lg = c->lsb_gyro;
        *acc = clip(nearbyint(*acc / la), GEEROS_REGISTER_MIN, GEEROS_REGISTER_MAX) * la;
        *gyro = clip(nearbyint(*gyro / lg), GEEROS_REGISTER_MIN, GEEROS_REGISTER_MAX) * lg;
    }
    if (c->accel_round) *acc = nearbyint(*acc * GEEROS_ACCEL_ROUNDING) / GEEROS_ACCEL_ROUNDING;
}

/* One event of robot r (its own slice of the output: no sharing between threads). */
static void event(const geeros_fast_arrays *A, int64_t r, geeros_fast_state *S, int64_t k,
                  int64_t code) {
    if (S->n_events < A->capacity) {
        int64_t *ev = A->events + 2 * (r * A->capacity + S->n_events);
        ev[0] = k, ev[1] = code;
    }
    ++S->n_events;
}

/* NaN-propagating running maximum (np.max's semantics). */
static double nanmax(double m, double v) { return (isnan(m) || v > m || isnan(v)) ? v : m; }

/* ---------------------------------------------------------------- one robot, by phases

   A tick of robot r is split as the Python engine splits it: phase_sense (disturbances,
   sensors, start rule, estimator, fall test: ControlProgram.sense), phase_act (the law or
   external voltages, actuators, events, metrics, the tick's signals), the period's
   integration (done for a whole block of robots, block_integrate) and phase_check (the end
   of the period: diverged, on the ground). The robot's state between ticks is a
   geeros_fast_state (generated from geeros.robot.FAST_STATE_FIELDS); the batch driver and
   the per-tick step driver both run these functions, so there is one closed-loop code.

   Time series inputs (A->vxref, A->xiref, A->push_frac) are indexed by kin, the tick's
   index in the call's series (stride c->ticks): the absolute tick S->k for the batch
   driver, the tick within the call for the step driver. */

/* Robot r at power-on (Simulation.reset). */
static void state_init(const geeros_fast_config *c, const geeros_fast_arrays *A, int64_t r,
                       geeros_fast_state *S) {
    memset(S, 0, sizeof(*S));
    memcpy(S->x, A->x0 + r * c->nx, (size_t)c->nx * sizeof(double));
    S->signe_ax = c->signe_power_on;
    S->mt = -INFINITY;
    S->t_ref = (c->t_disturb > 0.0) ? c->t_disturb : 0.0;
    S->last_late = NAN;
    S->peak = -INFINITY;
    S->fall_time = NAN;
}

/* Parameters of robot r at its current payload stage. */
static const double *stage_params(const geeros_fast_config *c, const geeros_fast_arrays *A,
                                  int64_t r, const geeros_fast_state *S) {
    return A->p_stage + (S->stage * c->n + r) * c->n_p;
}

/* Sensors.static_thetames: what the program reads of the body held still at x. */
static double static_thetames(const geeros_fast_config *c, const geeros_fast_arrays *A,
                              int64_t r, const double *x, double grav) {
    if (c->ideal) return x[4];
    double g0 = x[6] + A->bias[r];
    double acc = static_acc(c, x[4], grav, A->offset[r]);
    registers(c, &acc, &g0);
    return acc;
}

/* Sensors.hold_still: robot r was put in its pose S->x and held still a moment; filters
   and registers settle on the static reading, the encoder window and the A-Star's sample
   on the counts of the pose (nothing for ideal sensors or before the first sample). */
static void hold_still(const geeros_fast_config *c, const geeros_fast_arrays *A, int64_t r,
                       geeros_fast_state *S, double *hist) {
    if (c->ideal || !S->have_start) return;
    const double *p = stage_params(c, A, r, S), *x = S->x;
    const double acc0 = static_acc(c, x[4], p[c->i_g], A->offset[r]), gyro0 = x[6] + A->bias[r];
    S->fa = acc0;
    S->fg = gyro0;
    if (c->imu_timed) {
        S->ra = acc0;
        S->rg = gyro0;
    }
    S->na = S->ng = 0.0;
    double cD, cG;
    counts(c, x, p[c->i_R], p[c->i_W], &cD, &cG);
    if (c->astar_timed) {
        S->aD = cD;
        S->aG = cG;
    }
    if (c->speed_window && S->have_hist)
        for (int64_t i = 0; i < c->window + 1; ++i) {
            hist[2 * i] = cD;
            hist[2 * i + 1] = cG;
        }
}

/* The program's first half at tick S->k (Simulation._sense_tick). */
static void phase_sense(const geeros_fast_config *c, const geeros_fast_arrays *A, int64_t r,
                        geeros_fast_state *S, double *hist, int64_t kin) {
    const loop_rhs_fn rhs = RHS[2 * c->equations + c->variant];
    const int64_t k = S->k, W1 = c->window + 1, n = c->n;
    double *x = S->x, *w = S->w, *sig = S->sig;
    double imu[5], dx[16];
    while (S->stage < c->n_load && A->load_k_on[S->stage] <= k) ++S->stage;
    const double *p = stage_params(c, A, r, S);
    const double R = p[c->i_R], Wd = p[c->i_W], grav = p[c->i_g];
    const double h_imu = c->fixed_h_imu ? c->h_imu : p[c->i_a];
    /* Disturbances (disturbance_forces): pushes, then payload torques. */
    w[0] = w[1] = w[2] = 0.0;
    int64_t have_w = 0;
    for (int64_t j = 0; j < c->n_push; ++j) {
        const double frac = A->push_frac[j * c->ticks + kin];
        if (!(frac > 0.0)) continue;
        /* F = sign * fraction * force; [F R, F h cos(theta), -F y_p] */
        const double F = A->push_sign[j] * frac * A->push_force[j * n + r];
        const double hp = isnan(A->push_height[j]) ? p[c->i_a] : A->push_height[j];
        const double q[3] = {F * R, F * hp * cos(x[4]), -F * A->push_lateral[j]};
        for (int i = 0; i < 3; ++i) w[i] = have_w ? w[i] + q[i] : q[i];
        have_w = 1;
    }
    for (int64_t j = 0; j < S->stage; ++j) {
        if (!(A->load_k_torque[j] <= k && A->load_offset[j] != 0.0)) continue;
        /* mass * g * offset * cos(theta) in Q_theta */
        const double q[3] = {0.0, A->load_mass[j * n + r] * grav * A->load_offset[j] * cos(x[4]),
                             0.0};
        for (int i = 0; i < 3; ++i) w[i] = have_w ? w[i] + q[i] : q[i];
        have_w = 1;
    }
    /* Sensors.measure: this tick's numbers of the robot's stream */
    double z[3] = {0.0, 0.0, 0.0};
    if (!c->ideal || c->jitter) geeros_noise_tick(c->seed, A->robot_ids[r], (uint64_t)k, z);
    /* The wheel angles (theta_m, psi measurements) are not needed: no ported law uses them
       and they are not recorded. */
    double spd_D, spd_G, acc, gyro;
    if (c->ideal) {
        spd_D = (x[5] + Wd / 2 * x[7]) / R;
        spd_G = (x[5] - Wd / 2 * x[7]) / R;
    } else {
        if (!S->have_start) { /* Sensors._start: held still before the first tick */
            S->fa = static_acc(c, x[4], grav, A->offset[r]);
            S->fg = x[6] + A->bias[r];
            if (c->imu_timed) {
                S->ra = S->fa;
                S->rg = S->fg;
            }
            if (c->astar_timed) counts(c, x, R, Wd, &S->aD, &S->aG);
            S->have_start = 1;
        }
        double cD, cG;
        if (c->astar_timed) {
            cD = S->aD;
            cG = S->aG;
        } else {
            counts(c, x, R, Wd, &cD, &cG);
        }
        if (c->speed_window) {
            if (!S->have_hist) {
                for (int64_t i = 0; i < W1; ++i) {
                    hist[2 * i] = cD;
                    hist[2 * i + 1] = cG;
                }
                S->have_hist = 1;
                S->k_hist = 0;
            }
            const double *old = hist + 2 * ((S->k_hist + 1) % W1);
            spd_D = (cD - old[0]) * c->spd_factor;
            spd_G = (cG - old[1]) * c->spd_factor;
            hist[2 * (S->k_hist % W1)] = cD;
            hist[2 * (S->k_hist % W1) + 1] = cG;
            ++S->k_hist;
        } else {
            const double relw = c->enc_rel ? x[6] : 0.0;
            spd_D = (x[5] + Wd / 2 * x[7]) / R - relw;
            spd_G = (x[5] - Wd / 2 * x[7]) / R - relw;
        }
    }
    /* The program's vxmes, ximes (model yaw sign) with its own R and W. */
    const double vx = c->ideal ? (spd_D + spd_G) * (R / 2.0) : (spd_D + spd_G) * (c->R_p / 2.0);
    const double xi = c->ideal ? (spd_D - spd_G) * (R / Wd) : (spd_D - spd_G) * (c->R_p / c->W_p);
    const double off = A->offset[r];
    const double theta_static = (k == 0) ? static_thetames(c, A, r, x, grav) : 0.0;
    if (c->ideal) {
        acc = x[4];
        gyro = x[6];
    } else if (c->imu_timed) {
        /* the registers' latest latch, plus the noise filtered at the tick rate */
        if (c->lowpass) {
            S->na = S->na + c->alpha * (c->sd_acc * z[0] - S->na);
            S->ng = S->ng + c->alpha * (c->sd_gyro * z[1] - S->ng);
        } else {
            S->na = c->sd_acc * z[0];
            S->ng = c->sd_gyro * z[1];
        }
        acc = S->ra + S->na;
        gyro = S->rg + S->ng;
        registers(c, &acc, &gyro);
    } else {
        imu_reading(c, rhs, x, S->u, w, p, h_imu, grav, A->bias[r], S->frozen, imu, dx, &acc,
                    &gyro);
        acc = acc + off;
        if (c->sd_acc != 0.0) acc = acc + c->sd_acc * z[0];
        if (c->sd_gyro != 0.0) gyro = gyro + c->sd_gyro * z[1];
        if (c->lowpass) {
            S->fa = S->fa + c->alpha * (acc - S->fa);
            S->fg = S->fg + c->alpha * (gyro - S->fg);
            acc = S->fa;
            gyro = S->fg;
        }
        registers(c, &acc, &gyro);
    }
    const double thetames = acc;
    /* Timing: dt2 = T + e - e_prev */
    S->dt2 = c->T;
    S->e = 0.0;
    if (c->jitter) {
        S->e = c->jitter_s * z[2];
        S->dt2 = c->T + S->e - S->e_prev;
        S->e_prev = S->e;
    }
    /* ControlProgram.tick: start (level rule ax * signe_ax < 0, or the release at t = 0 of
       start="immediate"; "command" never starts here) */
    const int64_t was_running = S->running;
    const int64_t level = (thetames * c->start_gravity) * S->signe_ax < 0.0;
    int64_t want; /* pending: the twin's lift (Simulation.start) */
    if (c->start_mode == 2)
        want = S->pending;
    else if (c->start_mode == 0 && k == 0)
        want = 1;
    else
        want = S->pending || level;
    S->started = want && !was_running;
    S->pending = 0;
    if (S->started) {
        S->I1 = 0.0;
        S->I2 = 0.0;
        S->theta_est = (c->start_mode == 0 && k == 0) ? theta_static : 0.0;
        S->running = 1;
        S->fallen = 0;
    }
    /* Complementary filter:
       (tau * dt2 * gyro + dt2 * thetames + tau * thetaest) / (dt2 + tau) */
    const double tau = c->tau, dt2 = S->dt2;
    S->theta_est = (tau * dt2 * gyro + dt2 * thetames + tau * S->theta_est) / (dt2 + tau);
    if (!(was_running || S->started)) S->theta_est = 0.0; /* waiting: thetaest = 0 */
    /* Fall: abs(thetames) >= 1 g, signe_ax from the sign of thetames */
    S->fell = S->running && fabs(thetames) >= c->fall_threshold;
    if (S->fell) { /* ControlProgram.fall */
        S->running = 0;
        S->fallen = 1;
        S->signe_ax = (thetames > 0) ? 1.0 : -1.0;
    }
    /* en multiplies the program's measurements and set-points */
    const double en = (double)S->running;
    sig[SIG_THETAMES] = thetames, sig[SIG_GYRO] = gyro, sig[SIG_OMEGA_RD] = spd_D;
    sig[SIG_OMEGA_RG] = spd_G, sig[SIG_VX_MEAS] = vx * en, sig[SIG_XI_MEAS] = xi * en;
    sig[SIG_THETA_EST] = S->theta_est, sig[SIG_DT2] = dt2;
    sig[SIG_VXREF] = A->vxref[kin], sig[SIG_XIREF] = A->xiref[kin];
    sig[SIG_RUNNING] = en;
    /* Geeros.py zeroes the received set-points (x1, x2) at each start: this tick's law
       uses 0 (the signals keep what was received) */
    const int zero = c->received_refs && S->started;
    S->law_vxref = zero ? 0.0 : sig[SIG_VXREF];
    S->law_xiref = zero ? 0.0 : sig[SIG_XIREF];
    S->sensed = 1;
}

/* The program's second half (ControlProgram.control), the actuators (Actuators.apply),
   events and metrics; V_ext: the period's external voltages (2,), or NULL for the law. */
static void phase_act(const geeros_fast_config *c, const geeros_fast_arrays *A, int64_t r,
                      geeros_fast_state *S, const double *V_ext) {
    const int64_t k = S->k;
    const double t = (double)k * c->T, *x = S->x;
    double *sig = S->sig;
    const double *g = A->gains + r * 6, *m = A->mult + r * 4;
    const double en = (double)S->running, dt2 = S->dt2;
    const double vx_en = sig[SIG_VX_MEAS], xi_en = sig[SIG_XI_MEAS];
    const double om_en = sig[SIG_GYRO] * en, theta_est = S->theta_est;
    const double vxref = sig[SIG_VXREF], xiref = sig[SIG_XIREF];
    const double vxref_en = S->law_vxref * en, xiref_en = S->law_xiref * en;
    double V0, V1;
    if (V_ext != NULL) {
        /* the law is not called this period: these are the commands, running or not */
        V0 = V_ext[0];
        V1 = V_ext[1];
    } else if (c->controller == 0) {
        /* StockController.step */
        const double vx_cmd = g[0] * m[0] * (0.0 * vxref_en - vx_en) + S->I1;
        const double tilt_cmd = g[2] * (0.0 - om_en) + g[3] * (0.0 - theta_est);
        const double e_xi = -xiref_en - (-xi_en);
        const double xi_cmd = g[4] * m[2] * e_xi + S->I2;
        S->I1 = S->I1 + g[1] * m[1] * dt2 * (vxref_en - vx_en);
        S->I2 = S->I2 + g[5] * m[3] * dt2 * e_xi;
        const double base = vx_cmd + tilt_cmd;
        V0 = base - xi_cmd;
        V1 = base + xi_cmd;
    } else {
        /* StateFeedbackController.step */
        const double V_x =
            -(g[0] * theta_est + g[1] * m[0] * vx_en + g[2] * om_en + g[3] * m[1] * S->I1);
        const double V_psi = -(g[4] * m[2] * xi_en + g[5] * m[3] * S->I2);
        S->I1 = S->I1 + dt2 * (vx_en - vxref_en);
        S->I2 = S->I2 + dt2 * (xi_en - xiref_en);
        V0 = V_x + V_psi;
        V1 = V_x - V_psi;
    }
    const double Vc0 = (V_ext != NULL || S->running) ? V0 : 0.0;
    const double Vc1 = (V_ext != NULL || S->running) ? V1 : 0.0;
    /* Actuators.apply */
    double Va0 = Vc0, Va1 = Vc1, pwm0, pwm1, ap0, ap1;
    if (c->limit) {
        Va0 = clip(Va0, -c->v_limit, c->v_limit);
        Va1 = clip(Va1, -c->v_limit, c->v_limit);
    }
    const double vb = pymax(c->v_batt - c->discharge * t, 0.0);
    if (c->pwm) {
        /* the program divides by its last reading, floored at v_batt_floor */
        const double vb_read =
            c->battery_read > 0.0
                ? pymax(c->v_batt - c->discharge * (floor(t / c->battery_read) * c->battery_read),
                        0.0)
                : vb;
        const double vb_prog = pymax(vb_read, c->v_batt_floor);
        pwm0 = clip(trunc(GEEROS_PWM_FULL_SCALE * Va0 / vb_prog), -GEEROS_PWM_FULL_SCALE,
                    GEEROS_PWM_FULL_SCALE);
        pwm1 = clip(trunc(GEEROS_PWM_FULL_SCALE * Va1 / vb_prog), -GEEROS_PWM_FULL_SCALE,
                    GEEROS_PWM_FULL_SCALE);
        ap0 = pwm0 / GEEROS_PWM_FULL_SCALE * vb;
        ap1 = pwm1 / GEEROS_PWM_FULL_SCALE * vb;
    } else {
        if (vb > 0) {
            pwm0 = clip(GEEROS_PWM_FULL_SCALE * Va0 / vb, -GEEROS_PWM_FULL_SCALE,
                        GEEROS_PWM_FULL_SCALE);
            pwm1 = clip(GEEROS_PWM_FULL_SCALE * Va1 / vb, -GEEROS_PWM_FULL_SCALE,
                        GEEROS_PWM_FULL_SCALE);
        } else {
            pwm0 = Va0 * 0;
            pwm1 = Va1 * 0;
        }
        ap0 = clip(Va0, -vb, vb);
        ap1 = clip(Va1, -vb, vb);
    }
    /* Events of the program */
    if (S->started) {
        event(A, r, S, k, EV_START);
        if (S->status == ST_FELL && !S->frozen) S->status = ST_OK;
        if (!S->have_t0) { /* the metrics count from the first start */
            S->have_t0 = 1;
            S->t0 = t;
            S->t_ref = (c->t_disturb > S->t0) ? c->t_disturb : S->t0;
            S->mt = -INFINITY;
            S->last_late = NAN;
        }
    }
    if (S->fell) {
        event(A, r, S, k, EV_FALL);
        S->status = ST_FELL;
        if (isnan(S->fall_time)) S->fall_time = t;
    }
    /* Metrics (SimResult.metrics' definitions, reduced in tick order) */
    const double tilt = fabs(x[4]);
    S->mt = nanmax(S->mt, tilt);
    if (t >= S->t_ref && tilt > c->settle_threshold) S->last_late = t;
    S->peak = nanmax(nanmax(S->peak, fabs(ap0)), fabs(ap1));
    if (S->running) {
        const double ev = x[5] - vxref, ex = x[7] - xiref;
        S->speed_sq = S->speed_sq + ev * ev;
        S->yaw_sq = S->yaw_sq + ex * ex;
        ++S->run_count;
        if (fabs(Vc0) >= c->sat_limit || fabs(Vc1) >= c->sat_limit ||
            fabs(pwm0) >= GEEROS_PWM_FULL_SCALE || fabs(pwm1) >= GEEROS_PWM_FULL_SCALE)
            ++S->sat_count;
    }
    sig[SIG_V_RD_CMD] = Vc0, sig[SIG_V_RG_CMD] = Vc1, sig[SIG_V_RD] = ap0, sig[SIG_V_RG] = ap1;
    sig[SIG_PWM_RD] = pwm0, sig[SIG_PWM_RG] = pwm1, sig[SIG_V_BATT] = vb;
    S->fallen_tick = S->fallen || S->status == ST_FELL; /* Simulation.fallen, before the check */
    S->sensed = 0;
}

/* The end of the period (Simulation._check) on xn, the integrated state, and the
   applied voltages kept for the next period's latency. */
static void phase_check(const geeros_fast_config *c, const geeros_fast_arrays *A, int64_t r,
                        geeros_fast_state *S, const double *xn) {
    const int64_t k = S->k, nx = c->nx;
    double *x = S->x;
    if (!S->frozen) {
        int64_t bad = 0;
        for (int64_t i = 0; i < nx; ++i) bad |= !isfinite(xn[i]);
        if (bad) {
            S->frozen = 1;
            S->status = ST_DIVERGED;
            event(A, r, S, k, EV_DIVERGED);
        } else {
            memcpy(x, xn, (size_t)nx * sizeof(double));
            if (fabs(x[4]) >= c->fall_angle) {
                S->frozen = 1;
                if (S->status != ST_FELL) {
                    event(A, r, S, k, EV_GROUND);
                    if (isnan(S->fall_time)) S->fall_time = (double)k * c->T + c->T;
                }
                S->status = ST_FELL;
                /* lying at rest on the floor; the impact stops the program */
                x[4] = copysign(c->fall_angle, x[4]);
                for (int64_t i = 5; i < nx; ++i) x[i] = 0.0;
                if (S->running) { /* the fall test runs only while balancing */
                    S->running = 0;
                    S->fallen = 1;
                    S->pending = 0;
                    S->signe_ax = (x[4] > 0) ? 1.0 : -1.0;
                }
                /* Sensors.impact: the shock saturates the accelerometer */
                if (!c->ideal && S->have_start) {
                    const double hit = ((x[4] > 0) ? 1.0 : -1.0) * c->accel_range;
                    S->fa = hit;
                    if (c->imu_timed) S->ra = hit;
                }
            }
        }
    }
    S->u[0] = S->sig[SIG_V_RD];
    S->u[1] = S->sig[SIG_V_RG];
    ++S->k;
}

/* ---------------------------------------------------------------- a block of robots

   Up to GEEROS_BLOCK robots integrated side by side, structure of arrays (element i of lane
   j at [i * B + j]), through the block kernels of model/_kernels.c (the contract: every
   lane bit-identical to the scalar functions on that robot alone). Lanes past the block's
   robots (pads) copy its last robot; their results are never read back. */

#ifndef GEEROS_HAVE_RK4_BLOCK
#error "model/_kernels.c lacks the block kernels: regenerate it (python -m geeros.codegen)"
#endif
#define B GEEROS_BLOCK

typedef void (*block_coef_fn)(const double *, double *);
typedef void (*block_rhs_fn)(const double *, const double *, const double *, const double *,
                             double *);
typedef void (*block_rk4_fn)(int64_t, double, double *, const double *, const double *,
                             const double *);
static const block_coef_fn COEF_B[4] = {geeros_rigid_coef, geeros_inductance_coef,
                                        geeros_seed_rigid_coef, geeros_seed_inductance_coef};
static const block_rhs_fn RHS_B[4] = {geeros_rigid_rhs_block, geeros_inductance_rhs_block,
                                      geeros_seed_rigid_rhs_block,
                                      geeros_seed_inductance_rhs_block};
static const block_rk4_fn RK4_B[4] = {geeros_rigid_rk4_block, geeros_inductance_rk4_block,
                                      geeros_seed_rigid_rk4_block,
                                      geeros_seed_inductance_rk4_block};
#define BLOCK_NCOEF_MAX1 (GEEROS_RIGID_NCOEF > GEEROS_INDUCTANCE_NCOEF ? GEEROS_RIGID_NCOEF : GEEROS_INDUCTANCE_NCOEF)
#define BLOCK_NCOEF_MAX2 (GEEROS_SEED_RIGID_NCOEF > GEEROS_SEED_INDUCTANCE_NCOEF ? GEEROS_SEED_RIGID_NCOEF : GEEROS_SEED_INDUCTANCE_NCOEF)
#define BLOCK_NCOEF (BLOCK_NCOEF_MAX1 > BLOCK_NCOEF_MAX2 ? BLOCK_NCOEF_MAX1 : BLOCK_NCOEF_MAX2)

/* The SoA buffers of one block and, per lane, which robot and parameter stage it holds. */
typedef struct {
    double x[16 * B], dx[16 * B], u[2 * B], ua[2 * B], uj[2 * B], w[3 * B];
    double imu[5 * B], g[B], height[B];
    const double *p[B]; /* each lane's parameters (p_stage row) */
    int64_t split[B];
    int nb; /* lanes holding robots (the others are pads) */
    double coef[BLOCK_NCOEF * B];
    int64_t coef_robot[B], coef_stage[B]; /* coef's lane j holds this robot's stage */
} block_buf;

static void block_init(block_buf *bb) {
    memset(bb, 0, sizeof(*bb));
    for (int j = 0; j < B; ++j) bb->coef_robot[j] = bb->coef_stage[j] = -1;
}

/* Lane j's copy of x (nx) into the SoA buffer xs, and back. */
static void lane_put(double *xs, int j, const double *x, int64_t nx) {
    for (int64_t i = 0; i < nx; ++i) xs[i * B + j] = x[i];
}
static void lane_get(const double *xs, int j, double *x, int64_t nx) {
    for (int64_t i = 0; i < nx; ++i) x[i] = xs[i * B + j];
}

/* nsteps RK4 steps of h for every lane, inputs us held (SoA). */
static void block_rk4(const geeros_fast_config *c, block_buf *bb, int64_t nsteps,
                      const double *us) {
    if (nsteps <= 0) return;
    RK4_B[2 * c->equations + c->variant](nsteps, c->h, bb->x, us, bb->w, bb->coef);
}

/* The body's IMU kinematics of every lane at the state bb->x, inputs us (geeros_imu of the
   right-hand side), into bb->imu. */
static void block_imu(const geeros_fast_config *c, block_buf *bb, const double *us) {
    RHS_B[2 * c->equations + c->variant](bb->x, us, bb->w, bb->coef, bb->dx);
    geeros_imu_block(bb->x, bb->dx, bb->g, bb->height, bb->imu);
}

/* Loads lane j of the block with robot r's period: state, voltages, forces, parameters,
   the latency's split. */
static void lane_load(const geeros_fast_config *c, const geeros_fast_arrays *A, block_buf *bb,
                      int j, int64_t r, const geeros_fast_state *S) {
    lane_put(bb->x, j, S->x, c->nx);
    lane_put(bb->u, j, S->u, 2);
    bb->ua[j] = S->sig[SIG_V_RD];
    bb->ua[B + j] = S->sig[SIG_V_RG];
    lane_put(bb->w, j, S->w, 3);
    const double *p = stage_params(c, A, r, S);
    bb->p[j] = p;
    bb->g[j] = p[c->i_g];
    bb->height[j] = c->fixed_h_imu ? c->h_imu : p[c->i_a];
    if (bb->coef_robot[j] != r || bb->coef_stage[j] != S->stage) {
        double coef[BLOCK_NCOEF];
        COEF_B[2 * c->equations + c->variant](p, coef);
        for (int64_t i = 0; i < BLOCK_NCOEF; ++i) bb->coef[i * B + j] = coef[i];
        bb->coef_robot[j] = r;
        bb->coef_stage[j] = S->stage;
    }
    int64_t split = 0;
    if (c->delay != 0.0 || c->jitter) {
        /* np.clip(np.rint(lat / h), 0, nsub) */
        const double lat = c->delay + (c->jitter ? S->e : 0.0);
        const int64_t si = (int64_t)nearbyint(lat / c->h);
        split = si < 0 ? 0 : (si > c->nsub ? c->nsub : si);
    }
    bb->split[j] = split;
}

/* Lane j copies lane `from` (a pad lane: the block's last robot). */
static void lane_copy(const geeros_fast_config *c, block_buf *bb, int j, int from) {
    double tmp[16];
    lane_get(bb->x, from, tmp, c->nx);
    lane_put(bb->x, j, tmp, c->nx);
    for (int i = 0; i < 2; ++i) {
        bb->u[i * B + j] = bb->u[i * B + from];
        bb->ua[i * B + j] = bb->ua[i * B + from];
    }
    for (int i = 0; i < 3; ++i) bb->w[i * B + j] = bb->w[i * B + from];
    bb->p[j] = bb->p[from];
    bb->g[j] = bb->g[from];
    bb->height[j] = bb->height[from];
    if (bb->coef_robot[j] != bb->coef_robot[from] || bb->coef_stage[j] != bb->coef_stage[from]) {
        for (int64_t i = 0; i < BLOCK_NCOEF; ++i) bb->coef[i * B + j] = bb->coef[i * B + from];
        bb->coef_robot[j] = bb->coef_robot[from];
        bb->coef_stage[j] = bb->coef_stage[from];
    }
    bb->split[j] = bb->split[from];
}

/* Each lane's voltages of physics step s (1..nsub) into bb->uj: the previous command up to
   its latency split, the new one after. */
static void step_inputs(block_buf *bb, int64_t s) {
    for (int j = 0; j < B; ++j) {
        const int old = s <= bb->split[j];
        bb->uj[j] = old ? bb->u[j] : bb->ua[j];
        bb->uj[B + j] = old ? bb->u[B + j] : bb->ua[B + j];
    }
}

/* One period of the nb robots rs[0..nb) (Simulation._integrate, _integrate_substeps), then
   their end-of-period check. hist: each robot's encoder window (unused here). */
static void block_integrate(const geeros_fast_config *c, const geeros_fast_arrays *A,
                            block_buf *bb, int nb, const int64_t *rs, geeros_fast_state **S) {
    const int64_t nx = c->nx, nsub = c->nsub;
    bb->nb = nb;
    for (int j = 0; j < nb; ++j) lane_load(c, A, bb, j, rs[j], S[j]);
    for (int j = nb; j < B; ++j) lane_copy(c, bb, j, nb - 1);
    int uniform = 1; /* every lane splits the period at the same physics step */
    for (int j = 1; j < B; ++j) uniform &= bb->split[j] == bb->split[0];
    if (c->substeps) {
        /* One physics step at a time, the sensors seeing each step's end (IMU filter at
           1 kHz and its latch, A-Star). Frozen lanes do not move: restored after each step. */
        const int need_imu = c->imu_timed && c->accel_contam;
        for (int64_t s = 1; s <= nsub; ++s) {
            step_inputs(bb, s);
            block_rk4(c, bb, 1, bb->uj);
            for (int j = 0; j < nb; ++j)
                if (S[j]->frozen) lane_put(bb->x, j, S[j]->x, nx);
            if (need_imu) block_imu(c, bb, bb->uj);
            for (int j = 0; j < nb; ++j) {
                geeros_fast_state *St = S[j];
                const int64_t r = rs[j];
                double xl[16];
                lane_get(bb->x, j, xl, nx);
                if (c->imu_timed) {
                    /* imu_reading on the lane's result */
                    const double grav = bb->g[j];
                    double sa, sg;
                    if (c->accel_contam) {
                        double f0 = bb->imu[j], f3 = bb->imu[3 * B + j];
                        if (St->frozen) { /* lying at rest: f_fwd = -g sin(theta) */
                            f0 = -grav * sin(xl[4]);
                            f3 = 0.0;
                        }
                        sa = -f0 / grav;
                        sg = f3 + A->bias[r];
                    } else {
                        sa = sin(xl[4]);
                        sg = xl[6] + A->bias[r];
                    }
                    sa = sa + A->offset[r];
                    if (c->lowpass) {
                        St->fa = St->fa + c->alpha_h * (sa - St->fa);
                        St->fg = St->fg + c->alpha_h * (sg - St->fg);
                    } else {
                        St->fa = sa;
                        St->fg = sg;
                    }
                    if ((St->k * nsub + s) % c->reg_period == A->reg_phase[r]) {
                        St->ra = St->fa;
                        St->rg = St->fg;
                    }
                }
                if (c->astar_timed && A->astar_sub[r] == s) {
                    const double *p = bb->p[j];
                    counts(c, xl, p[c->i_R], p[c->i_W], &St->aD, &St->aG);
                }
            }
        }
    } else if (uniform) {
        block_rk4(c, bb, bb->split[0], bb->u);
        block_rk4(c, bb, nsub - bb->split[0], bb->ua);
    } else {
        /* lanes split the period differently (jitter): one step at a time, each lane's
           voltages of that step; s steps then nsub - s are the same numbers */
        for (int64_t s = 1; s <= nsub; ++s) {
            step_inputs(bb, s);
            block_rk4(c, bb, 1, bb->uj);
        }
    }
    for (int j = 0; j < nb; ++j) {
        double xn[16];
        lane_get(bb->x, j, xn, nx);
        phase_check(c, A, rs[j], S[j], xn);
    }
}

/* ---------------------------------------------------------------- the batch driver */

/* The batch driver's shared state: the next robot to take, robots done. */
typedef struct {
    const geeros_fast_config *c;
    const geeros_fast_arrays *A;
    int64_t next, done, failed;
    pthread_mutex_t lock; /* progress reports, in increasing order */
    int64_t reported;
} batch;

/* Robots r0 .. r0 + nb - 1, whole runs in lockstep, tick by tick. */
static void run_block(const geeros_fast_config *c, const geeros_fast_arrays *A, int64_t r0,
                      int nb, block_buf *bb, geeros_fast_state *states, double *hist) {
    const int64_t nx = c->nx, K = c->ticks, W1 = c->window + 1;
    int64_t rs[B];
    geeros_fast_state *S[B];
    for (int j = 0; j < nb; ++j) {
        rs[j] = r0 + j;
        S[j] = states + j;
        state_init(c, A, rs[j], S[j]);
    }
    for (int64_t k = 0; k < K; ++k) {
        for (int j = 0; j < nb; ++j) {
            const int64_t r = rs[j];
            geeros_fast_state *St = S[j];
            phase_sense(c, A, r, St, hist + j * 2 * W1, k);
            phase_act(c, A, r, St, NULL);
            /* Record: the chosen signals (states, then FAST_SIGNALS), every rec_every ticks */
            const int64_t slot = A->rec_slot[r];
            if (slot >= 0 && k % c->rec_every == 0) {
                double all[16 + GEEROS_N_SIGNALS];
                for (int64_t i = 0; i < nx; ++i) all[i] = St->x[i];
                memcpy(all + nx, St->sig, sizeof(St->sig));
                const int64_t js = k / c->rec_every, NS = c->n_rec_samples, NR = c->n_rec_robots;
                for (int64_t i = 0; i < c->n_rec_signals; ++i)
                    A->signals[(i * NS + js) * NR + slot] = all[A->rec_signal[i]];
            }
            if (k == K - 1) {
                A->metrics[r * GEEROS_N_METRICS + MET_FINAL_X] = St->x[0];
                A->metrics[r * GEEROS_N_METRICS + MET_FINAL_Y] = St->x[1];
            }
        }
        block_integrate(c, A, bb, nb, rs, S);
    }
    for (int j = 0; j < nb; ++j) {
        const geeros_fast_state *St = S[j];
        const int64_t r = rs[j];
        A->status[r] = St->status;
        A->n_events[r] = St->n_events;
        double *met = A->metrics + r * GEEROS_N_METRICS;
        met[MET_MAX_TILT] = St->mt, met[MET_T0] = St->t0, met[MET_T_REF] = St->t_ref;
        met[MET_LAST_LATE] = St->last_late, met[MET_SPEED_SQ] = St->speed_sq;
        met[MET_YAW_SQ] = St->yaw_sq, met[MET_RUN_COUNT] = (double)St->run_count;
        met[MET_PEAK_VOLTAGE] = St->peak, met[MET_SAT_COUNT] = (double)St->sat_count;
        met[MET_FALL_TIME] = St->fall_time;
    }
}

/* A worker: takes blocks of GEEROS_BLOCK robots until none is left (any order and any
   block boundaries give the same results: each robot's run depends on its own inputs and
   stream only, and each lane of the block kernels on its own lane only). */
static void *worker(void *arg) {
    batch *b = (batch *)arg;
    const geeros_fast_config *c = b->c;
    const int64_t n = c->n;
    double *hist = malloc((size_t)(c->window + 1) * 2 * B * sizeof(double));
    block_buf *bb = malloc(sizeof(block_buf));
    geeros_fast_state *states = malloc(B * sizeof(geeros_fast_state));
    if (hist == NULL || bb == NULL || states == NULL) {
        __atomic_store_n(&b->failed, 1, __ATOMIC_SEQ_CST);
        free(hist), free(bb), free(states);
        return NULL;
    }
    block_init(bb);
    for (;;) {
        const int64_t r0 = __atomic_fetch_add(&b->next, B, __ATOMIC_SEQ_CST);
        if (r0 >= n) break;
        const int nb = (int)((n - r0) < B ? (n - r0) : B);
        run_block(c, b->A, r0, nb, bb, states, hist);
        const int64_t done = __atomic_add_fetch(&b->done, nb, __ATOMIC_SEQ_CST);
        const int64_t every = b->A->progress_every;
        if (b->A->progress && ((done / every) != ((done - nb) / every) || done == n)) {
            /* the robots done by now, never fewer than a report already made */
            pthread_mutex_lock(&b->lock);
            const int64_t now = __atomic_load_n(&b->done, __ATOMIC_SEQ_CST);
            if (now > b->reported) {
                b->reported = now;
                b->A->progress(now, n);
            }
            pthread_mutex_unlock(&b->lock);
        }
    }
    free(hist), free(bb), free(states);
    return NULL;
}

/* Runs every robot on c->threads threads (the calling one included). Returns 0, or -1 if
   memory or a thread could not be had (nothing is then guaranteed about the outputs). */
int64_t geeros_fast_run(const geeros_fast_config *c, const geeros_fast_arrays *A) {
    batch b = {c, A, 0, 0, 0, PTHREAD_MUTEX_INITIALIZER, 0};
    const int64_t blocks = (c->n + B - 1) / B;
    int64_t extra = (c->threads > 1 ? c->threads : 1) - 1;
    if (extra > blocks - 1) extra = blocks > 1 ? blocks - 1 : 0;
    pthread_t *ids = extra ? malloc((size_t)extra * sizeof(pthread_t)) : NULL;
    if (extra && ids == NULL) extra = 0;
    int64_t started = 0;
    for (; started < extra; ++started)
        if (pthread_create(&ids[started], NULL, worker, &b) != 0) break;
    worker(&b);
    for (int64_t i = 0; i < started; ++i) pthread_join(ids[i], NULL);
    free(ids);
    return (b.done != c->n) ? -1 : 0;
}

/* ---------------------------------------------------------------- the per-tick step driver

   The twin's and Simulation's driver: the caller keeps the n robots' states (S, n
   geeros_fast_state) and encoder windows (hist, n x (window + 1) x 2) between calls and
   gives each call's inputs. A->vxref, A->xiref (nticks,) and A->push_frac (n_push, nticks)
   are this call's series (c->ticks, their stride, at least nticks); payload ticks
   (A->load_k_on, load_k_torque) are absolute; A->events receives each robot's events of
   this call (S->n_events of them). The same phase functions as the batch driver. */

/* Robots at power-on: n states from A->x0. */
void geeros_fast_init(const geeros_fast_config *c, const geeros_fast_arrays *A,
                      geeros_fast_state *S) {
    for (int64_t r = 0; r < c->n; ++r) state_init(c, A, r, S + r);
}

/* The coming tick measured (Simulation.sense): phase_sense for every robot not already
   sensed; out (n, nx + GEEROS_N_SIGNALS) or NULL: the state and the tick's signals
   (those of the sense phase). */
void geeros_fast_sense(const geeros_fast_config *c, const geeros_fast_arrays *A,
                       geeros_fast_state *S, double *hist, double *out) {
    const int64_t nx = c->nx, W1 = c->window + 1, row = nx + GEEROS_N_SIGNALS;
    for (int64_t r = 0; r < c->n; ++r) {
        if (!S[r].sensed) {
            S[r].n_events = 0;
            phase_sense(c, A, r, S + r, hist + r * 2 * W1, 0);
        }
        if (out != NULL) {
            memcpy(out + r * row, S[r].x, (size_t)nx * sizeof(double));
            memcpy(out + r * row + nx, S[r].sig, sizeof(S[r].sig));
        }
    }
}

/* nticks ticks of every robot (Simulation.step), in blocks of GEEROS_BLOCK. V_ext:
   (nticks, n, 2) external voltages, or NULL for the program's law; out: (nticks, n,
   nx + GEEROS_N_SIGNALS) or NULL, each tick's state (at the tick's start) and signals.
   A robot already sensed (geeros_fast_sense) starts with that measured tick. Returns 0,
   or -1 without memory. */
int64_t geeros_fast_step(const geeros_fast_config *c, const geeros_fast_arrays *A,
                         geeros_fast_state *S, double *hist, int64_t nticks,
                         const double *V_ext, double *out) {
    const int64_t n = c->n, nx = c->nx, W1 = c->window + 1, row = nx + GEEROS_N_SIGNALS;
    block_buf *bb = malloc(sizeof(block_buf));
    if (bb == NULL) return -1;
    block_init(bb);
    for (int64_t r = 0; r < n; ++r)
        if (!S[r].sensed) S[r].n_events = 0;
    for (int64_t r0 = 0; r0 < n; r0 += B) {
        const int nb = (int)((n - r0) < B ? (n - r0) : B);
        int64_t rs[B];
        geeros_fast_state *Sb[B];
        for (int j = 0; j < nb; ++j) rs[j] = r0 + j, Sb[j] = S + r0 + j;
        for (int64_t kin = 0; kin < nticks; ++kin) {
            for (int j = 0; j < nb; ++j) {
                const int64_t r = rs[j];
                if (!Sb[j]->sensed) phase_sense(c, A, r, Sb[j], hist + r * 2 * W1, kin);
                phase_act(c, A, r, Sb[j], V_ext ? V_ext + (kin * n + r) * 2 : NULL);
                if (out != NULL) {
                    double *o = out + (kin * n + r) * row;
                    memcpy(o, Sb[j]->x, (size_t)nx * sizeof(double));
                    memcpy(o + nx, Sb[j]->sig, sizeof(Sb[j]->sig));
                }
            }
            block_integrate(c, A, bb, nb, rs, Sb);
        }
    }
    free(bb);
    return 0;
}

/* The twin's lift (Simulation.start) of the robots of mask that are stopped: each starts at
   its next tick; one lying on the ground is put back upright at rest where it lies, held
   still a moment. (The caller refuses a start when none is stopped.) */
void geeros_fast_start(const geeros_fast_config *c, const geeros_fast_arrays *A,
                       geeros_fast_state *S, double *hist, const int64_t *mask) {
    const int64_t W1 = c->window + 1;
    for (int64_t r = 0; r < c->n; ++r) {
        geeros_fast_state *St = S + r;
        if (!mask[r] || St->running) continue;
        St->pending = 1;
        if (St->frozen && St->status == ST_FELL) {
            St->x[4] = 0.0;
            for (int64_t i = 5; i < c->nx; ++i) St->x[i] = 0.0; /* v_m, omega, xi, currents */
            St->frozen = 0;
            hold_still(c, A, r, St, hist + r * 2 * W1);
        }
    }
}

/* Robots of mask put down by hand in states x (n, nx) (Simulation.place): held still there,
   status ok, restarted at once with the estimate the program reads of the pose. */
void geeros_fast_place(const geeros_fast_config *c, const geeros_fast_arrays *A,
                       geeros_fast_state *S, double *hist, const int64_t *mask, const double *x) {
    const int64_t W1 = c->window + 1, nx = c->nx;
    for (int64_t r = 0; r < c->n; ++r) {
        geeros_fast_state *St = S + r;
        if (!mask[r]) continue;
        memcpy(St->x, x + r * nx, (size_t)nx * sizeof(double));
        St->u[0] = St->u[1] = 0.0;
        St->frozen = 0;
        St->status = ST_OK;
        hold_still(c, A, r, St, hist + r * 2 * W1);
        /* ControlProgram.restart */
        St->pending = 0;
        St->I1 = St->I2 = 0.0;
        St->theta_est = static_thetames(c, A, r, St->x, stage_params(c, A, r, St)[c->i_g]);
        St->running = 1;
        St->fallen = 0;
    }
}
