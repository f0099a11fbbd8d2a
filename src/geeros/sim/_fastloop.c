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
   translation unit so that the RK4 below inlines the right-hand side: the parameter-only
   sub-expressions (and the -fno-math-errno pow calls on parameters) are then computed once
   per call instead of four times per step. The same operations in the same order as the
   kernels' rk4_batch, so the same numbers as the library the Python engine calls. */
#include "../model/_kernels.c"

typedef void (*loop_rhs_fn)(const double *, const double *, const double *, const double *,
                            double *);
typedef void (*loop_rk4_fn)(int64_t, double, double *, const double *, const double *,
                            const double *);
#if defined(__GNUC__)
#define GEEROS_FLATTEN __attribute__((flatten))
#else
#define GEEROS_FLATTEN
#endif
/* One robot, nsteps RK4 steps of h with inputs held: rk4_batch's arithmetic, rhs inlined. */
#define GEEROS_LOOP_RK4(NAME, RHS, NX)                                                     \
    static GEEROS_FLATTEN void NAME(int64_t nsteps, double h, double *xr, const double *ur, \
                                    const double *wr, const double *pr) {                   \
        double k1[NX], k2[NX], k3[NX], k4[NX], xt[NX];                                      \
        for (int64_t s = 0; s < nsteps; ++s) {                                              \
            RHS(xr, ur, wr, pr, k1);                                                        \
            for (int i = 0; i < NX; ++i) xt[i] = xr[i] + 0.5 * h * k1[i];                   \
            RHS(xt, ur, wr, pr, k2);                                                        \
            for (int i = 0; i < NX; ++i) xt[i] = xr[i] + 0.5 * h * k2[i];                   \
            RHS(xt, ur, wr, pr, k3);                                                        \
            for (int i = 0; i < NX; ++i) xt[i] = xr[i] + h * k3[i];                         \
            RHS(xt, ur, wr, pr, k4);                                                        \
            for (int i = 0; i < NX; ++i)                                                    \
                xr[i] = xr[i] + (h / 6.0) * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);    \
        }                                                                                   \
    }
GEEROS_LOOP_RK4(loop_rigid_rk4, geeros_rigid_rhs, 8)
GEEROS_LOOP_RK4(loop_inductance_rk4, geeros_inductance_rhs, 10)
GEEROS_LOOP_RK4(loop_seed_rigid_rk4, geeros_seed_rigid_rhs, 8)
GEEROS_LOOP_RK4(loop_seed_inductance_rk4, geeros_seed_inductance_rhs, 10)
/* Indexed by 2 * equations + variant. */
static const loop_rhs_fn RHS[4] = {geeros_rigid_rhs, geeros_inductance_rhs,
                                   geeros_seed_rigid_rhs, geeros_seed_inductance_rhs};
static const loop_rk4_fn RK4[4] = {loop_rigid_rk4, loop_inductance_rk4, loop_seed_rigid_rk4,
                                   loop_seed_inductance_rk4};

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
static void event(const geeros_fast_arrays *A, int64_t r, int64_t *count, int64_t k,
                  int64_t code) {
    if (*count < A->capacity) {
        int64_t *ev = A->events + 2 * (r * A->capacity + *count);
        ev[0] = k, ev[1] = code;
    }
    ++*count;
}

/* NaN-propagating running maximum (np.max's semantics). */
static double nanmax(double m, double v) { return (isnan(m) || v > m || isnan(v)) ? v : m; }

/* Robot r's whole run; hist is scratch room for its encoder window ((window + 1) x 2). */
static void run_robot(const geeros_fast_config *c, const geeros_fast_arrays *A, int64_t r,
                      double *hist) {
    const loop_rhs_fn rhs = RHS[2 * c->equations + c->variant];
    const loop_rk4_fn rk4 = RK4[2 * c->equations + c->variant];
    const int64_t n = c->n, nx = c->nx, K = c->ticks, W1 = c->window + 1;
    int64_t n_events = 0;
    {
        double x[16], xn[16], dx[16], u[2] = {0.0, 0.0}, imu[5];
        memcpy(x, A->x0 + r * nx, (size_t)nx * sizeof(double));
        const uint64_t id = A->robot_ids[r];
        const int64_t slot = A->rec_slot[r];
        const int need_noise = !c->ideal || c->jitter;
        /* Streamed metrics (FAST_METRICS) */
        double mt = -INFINITY, t0 = 0.0, t_ref = (c->t_disturb > 0.0) ? c->t_disturb : 0.0;
        double last_late = NAN, speed_sq = 0.0, yaw_sq = 0.0, peak = -INFINITY;
        double fall_time = NAN;
        int64_t have_t0 = 0, run_count = 0, sat_count = 0;
        int64_t k_hist = 0, have_hist = 0, have_start = 0;
        double fa = 0.0, fg = 0.0, e_prev = 0.0, theta_est = 0.0;
        double ra = 0.0, rg = 0.0, na = 0.0, ng = 0.0, aD = 0.0, aG = 0.0;
        double I1 = 0.0, I2 = 0.0; /* I_v, I_xi (stock) or eta_v, eta_xi */
        int64_t running = 0;
        double signe_ax = c->signe_power_on;
        int64_t frozen = 0, status = ST_OK, stage = 0;
        const double *g = A->gains + r * 6, *m = A->mult + r * 4;
        for (int64_t k = 0; k < K; ++k) {
            const double t = (double)k * c->T;
            while (stage < c->n_load && A->load_k_on[stage] <= k) ++stage;
            const double *p = A->p_stage + (stage * n + r) * c->n_p;
            const double R = p[c->i_R], Wd = p[c->i_W], grav = p[c->i_g];
            double h_imu = c->fixed_h_imu ? c->h_imu : p[c->i_a];
            /* Disturbances (disturbance_forces): pushes, then payload torques. */
            double w[3] = {0.0, 0.0, 0.0};
            int64_t have_w = 0;
            for (int64_t j = 0; j < c->n_push; ++j) {
                const double frac = A->push_frac[j * K + k];
                if (!(frac > 0.0)) continue;
                /* F = sign * fraction * force; [F R, F h cos(theta), -F y_p] */
                const double F = A->push_sign[j] * frac * A->push_force[j * n + r];
                const double hp = isnan(A->push_height[j]) ? p[c->i_a] : A->push_height[j];
                const double q[3] = {F * R, F * hp * cos(x[4]), -F * A->push_lateral[j]};
                for (int i = 0; i < 3; ++i) w[i] = have_w ? w[i] + q[i] : q[i];
                have_w = 1;
            }
            for (int64_t j = 0; j < stage; ++j) {
                if (!(A->load_k_torque[j] <= k && A->load_offset[j] != 0.0)) continue;
                /* mass * g * offset * cos(theta) in Q_theta */
                const double q[3] = {
                    0.0, A->load_mass[j * n + r] * grav * A->load_offset[j] * cos(x[4]), 0.0};
                for (int i = 0; i < 3; ++i) w[i] = have_w ? w[i] + q[i] : q[i];
                have_w = 1;
            }
            /* Sensors.measure: this tick's numbers of the robot's stream */
            double z[3] = {0.0, 0.0, 0.0};
            if (need_noise) geeros_noise_tick(c->seed, id, (uint64_t)k, z);
            /* The wheel angles (theta_m, psi measurements) are not needed: no ported law
               uses them and they are not recorded. */
            double spd_D, spd_G, acc, gyro;
            if (c->ideal) {
                spd_D = (x[5] + Wd / 2 * x[7]) / R;
                spd_G = (x[5] - Wd / 2 * x[7]) / R;
            } else {
                if (!have_start) { /* Sensors._start: held still before the first tick */
                    fa = static_acc(c, x[4], grav, A->offset[r]);
                    fg = x[6] + A->bias[r];
                    if (c->imu_timed) {
                        ra = fa;
                        rg = fg;
                    }
                    if (c->astar_timed) counts(c, x, R, Wd, &aD, &aG);
                    have_start = 1;
                }
                double cD, cG;
                if (c->astar_timed) {
                    cD = aD;
                    cG = aG;
                } else {
                    counts(c, x, R, Wd, &cD, &cG);
                }
                if (c->speed_window) {
                    if (!have_hist) {
                        for (int64_t i = 0; i < W1; ++i) {
                            hist[2 * i] = cD;
                            hist[2 * i + 1] = cG;
                        }
                        have_hist = 1;
                        k_hist = 0;
                    }
                    const double *old = hist + 2 * ((k_hist + 1) % W1);
                    spd_D = (cD - old[0]) * c->spd_factor;
                    spd_G = (cG - old[1]) * c->spd_factor;
                    hist[2 * (k_hist % W1)] = cD;
                    hist[2 * (k_hist % W1) + 1] = cG;
                    ++k_hist;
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
            double theta_static = 0.0;
            if (k == 0) { /* Sensors.static_thetames: the pose held still, read */
                if (c->ideal) {
                    theta_static = x[4];
                } else {
                    double g0 = x[6] + A->bias[r];
                    theta_static = static_acc(c, x[4], grav, off);
                    registers(c, &theta_static, &g0);
                }
            }
            if (c->ideal) {
                acc = x[4];
                gyro = x[6];
            } else if (c->imu_timed) {
                /* the registers' latest latch, plus the noise filtered at the tick rate */
                if (c->lowpass) {
                    na = na + c->alpha * (c->sd_acc * z[0] - na);
                    ng = ng + c->alpha * (c->sd_gyro * z[1] - ng);
                } else {
                    na = c->sd_acc * z[0];
                    ng = c->sd_gyro * z[1];
                }
                acc = ra + na;
                gyro = rg + ng;
                registers(c, &acc, &gyro);
            } else {
                imu_reading(c, rhs, x, u, w, p, h_imu, grav, A->bias[r], frozen, imu, dx, &acc,
                            &gyro);
                acc = acc + off;
                if (c->sd_acc != 0.0) acc = acc + c->sd_acc * z[0];
                if (c->sd_gyro != 0.0) gyro = gyro + c->sd_gyro * z[1];
                if (c->lowpass) {
                    fa = fa + c->alpha * (acc - fa);
                    fg = fg + c->alpha * (gyro - fg);
                    acc = fa;
                    gyro = fg;
                }
                registers(c, &acc, &gyro);
            }
            const double thetames = acc;
            /* Timing: dt2 = T + e - e_prev */
            double dt2 = c->T, e = 0.0;
            if (c->jitter) {
                e = c->jitter_s * z[2];
                dt2 = c->T + e - e_prev;
                e_prev = e;
            }
            const double vxref = A->vxref[k], xiref = A->xiref[k];
            /* ControlProgram.tick: start (level rule ax * signe_ax < 0, or the release at
               t = 0 of start="immediate"; "command" never starts here) */
            const int64_t was_running = running;
            const int64_t level = (thetames * c->start_gravity) * signe_ax < 0.0;
            int64_t want;
            if (c->start_mode == 2)
                want = 0;
            else if (c->start_mode == 0 && k == 0)
                want = 1;
            else
                want = level;
            const int64_t started = want && !was_running;
            if (started) {
                I1 = 0.0;
                I2 = 0.0;
                theta_est = (c->start_mode == 0 && k == 0) ? theta_static : 0.0;
                running = 1;
            }
            /* Complementary filter:
               (tau * dt2 * gyro + dt2 * thetames + tau * thetaest) / (dt2 + tau) */
            const double tau = c->tau;
            theta_est = (tau * dt2 * gyro + dt2 * thetames + tau * theta_est) / (dt2 + tau);
            if (!(was_running || started)) theta_est = 0.0; /* waiting: thetaest = 0 */
            const double omega_est = gyro;
            /* Fall: abs(thetames) >= 1 g, signe_ax from the sign of thetames */
            const int64_t fell = running && fabs(thetames) >= c->fall_threshold;
            if (fell) {
                running = 0;
                signe_ax = (thetames > 0) ? 1.0 : -1.0;
            }
            /* en multiplies the program's measurements and set-points */
            const double en = (double)running;
            const double vx_en = vx * en, xi_en = xi * en, om_en = omega_est * en;
            const double vxref_en = vxref * en, xiref_en = xiref * en;
            double V0, V1;
            if (c->controller == 0) {
                /* StockController.step */
                const double vx_cmd = g[0] * m[0] * (0.0 * vxref_en - vx_en) + I1;
                const double tilt_cmd = g[2] * (0.0 - om_en) + g[3] * (0.0 - theta_est);
                const double e_xi = -xiref_en - (-xi_en);
                const double xi_cmd = g[4] * m[2] * e_xi + I2;
                I1 = I1 + g[1] * m[1] * dt2 * (vxref_en - vx_en);
                I2 = I2 + g[5] * m[3] * dt2 * e_xi;
                const double base = vx_cmd + tilt_cmd;
                V0 = base - xi_cmd;
                V1 = base + xi_cmd;
            } else {
                /* StateFeedbackController.step */
                const double V_x = -(g[0] * theta_est + g[1] * m[0] * vx_en + g[2] * om_en +
                                     g[3] * m[1] * I1);
                const double V_psi = -(g[4] * m[2] * xi_en + g[5] * m[3] * I2);
                I1 = I1 + dt2 * (vx_en - vxref_en);
                I2 = I2 + dt2 * (xi_en - xiref_en);
                V0 = V_x + V_psi;
                V1 = V_x - V_psi;
            }
            const double Vc0 = running ? V0 : 0.0, Vc1 = running ? V1 : 0.0;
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
                        ? pymax(c->v_batt - c->discharge * (floor(t / c->battery_read) *
                                                            c->battery_read), 0.0)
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
            if (started) {
                event(A, r, &n_events, k, EV_START);
                if (status == ST_FELL && !frozen) status = ST_OK;
                if (!have_t0) { /* the metrics count from the first start */
                    have_t0 = 1;
                    t0 = t;
                    t_ref = (c->t_disturb > t0) ? c->t_disturb : t0;
                    mt = -INFINITY;
                    last_late = NAN;
                }
            }
            if (fell) {
                event(A, r, &n_events, k, EV_FALL);
                status = ST_FELL;
                if (isnan(fall_time)) fall_time = t;
            }
            /* Metrics (SimResult.metrics' definitions, reduced in tick order) */
            {
                const double tilt = fabs(x[4]);
                mt = nanmax(mt, tilt);
                if (t >= t_ref && tilt > c->settle_threshold) last_late = t;
                peak = nanmax(nanmax(peak, fabs(ap0)), fabs(ap1));
                if (running) {
                    const double ev = x[5] - vxref, ex = x[7] - xiref;
                    speed_sq = speed_sq + ev * ev;
                    yaw_sq = yaw_sq + ex * ex;
                    ++run_count;
                    if (fabs(Vc0) >= c->sat_limit || fabs(Vc1) >= c->sat_limit ||
                        fabs(pwm0) >= GEEROS_PWM_FULL_SCALE || fabs(pwm1) >= GEEROS_PWM_FULL_SCALE)
                        ++sat_count;
                }
            }
            /* Record: the chosen signals (states, then FAST_SIGNALS), every rec_every ticks */
            if (slot >= 0 && k % c->rec_every == 0) {
                double all[16 + GEEROS_N_SIGNALS];
                for (int64_t i = 0; i < nx; ++i) all[i] = x[i];
                double *rec = all + nx;
                rec[SIG_THETAMES] = thetames, rec[SIG_GYRO] = gyro, rec[SIG_OMEGA_RD] = spd_D;
                rec[SIG_OMEGA_RG] = spd_G, rec[SIG_VX_MEAS] = vx_en, rec[SIG_XI_MEAS] = xi_en;
                rec[SIG_THETA_EST] = theta_est, rec[SIG_DT2] = dt2, rec[SIG_V_RD_CMD] = Vc0;
                rec[SIG_V_RG_CMD] = Vc1, rec[SIG_V_RD] = ap0, rec[SIG_V_RG] = ap1;
                rec[SIG_PWM_RD] = pwm0, rec[SIG_PWM_RG] = pwm1, rec[SIG_V_BATT] = vb;
                rec[SIG_VXREF] = vxref, rec[SIG_XIREF] = xiref, rec[SIG_RUNNING] = (double)running;
                const int64_t j = k / c->rec_every, S = c->n_rec_samples, NR = c->n_rec_robots;
                for (int64_t i = 0; i < c->n_rec_signals; ++i)
                    A->signals[(i * S + j) * NR + slot] = all[A->rec_signal[i]];
            }
            if (k == K - 1) {
                A->metrics[r * GEEROS_N_METRICS + MET_FINAL_X] = x[0];
                A->metrics[r * GEEROS_N_METRICS + MET_FINAL_Y] = x[1];
            }
            /* Integrate the period (zero-order hold; previous command for the latency) */
            const double ua[2] = {ap0, ap1};
            if (c->substeps) {
                /* Simulation._integrate_substeps: one physics step at a time, the sensors
                   seeing each step's end (IMU filter at 1 kHz and its latch, A-Star). */
                int64_t split = 0;
                if (c->delay != 0.0 || c->jitter) {
                    const double lat = c->delay + (c->jitter ? e : 0.0);
                    int64_t si = (int64_t)nearbyint(lat / c->h);
                    split = si < 0 ? 0 : (si > c->nsub ? c->nsub : si);
                }
                memcpy(xn, x, (size_t)nx * sizeof(double));
                for (int64_t j = 1; j <= c->nsub; ++j) {
                    const double *uj = (j <= split) ? u : ua;
                    if (!frozen) rk4(1, c->h, xn, uj, w, p);
                    if (c->imu_timed) {
                        double sa, sg;
                        imu_reading(c, rhs, xn, uj, w, p, h_imu, grav, A->bias[r], frozen, imu,
                                    dx, &sa, &sg);
                        sa = sa + A->offset[r];
                        if (c->lowpass) {
                            fa = fa + c->alpha_h * (sa - fa);
                            fg = fg + c->alpha_h * (sg - fg);
                        } else {
                            fa = sa;
                            fg = sg;
                        }
                        if ((k * c->nsub + j) % c->reg_period == A->reg_phase[r]) {
                            ra = fa;
                            rg = fg;
                        }
                    }
                    if (c->astar_timed && A->astar_sub[r] == j) counts(c, xn, R, Wd, &aD, &aG);
                }
            }
            if (!frozen) {
                if (!c->substeps) memcpy(xn, x, (size_t)nx * sizeof(double));
                int64_t s = c->substeps ? 0 : c->nsub;
                if (!c->substeps && (c->delay != 0.0 || c->jitter)) {
                    const double lat = c->delay + (c->jitter ? e : 0.0);
                    int64_t si = (int64_t)nearbyint(lat / c->h);
                    s = si < 0 ? 0 : (si > c->nsub ? c->nsub : si);
                    if (s > 0) rk4(s, c->h, xn, u, w, p);
                    s = c->nsub - s;
                }
                if (s > 0) rk4(s, c->h, xn, ua, w, p);
                /* Simulation._check */
                int64_t bad = 0;
                for (int64_t i = 0; i < nx; ++i) bad |= !isfinite(xn[i]);
                if (bad) {
                    frozen = 1;
                    status = ST_DIVERGED;
                    event(A, r, &n_events, k, EV_DIVERGED);
                } else {
                    memcpy(x, xn, (size_t)nx * sizeof(double));
                    if (fabs(x[4]) >= c->fall_angle) {
                        frozen = 1;
                        if (status != ST_FELL) {
                            event(A, r, &n_events, k, EV_GROUND);
                            if (isnan(fall_time)) fall_time = (double)k * c->T + c->T;
                        }
                        status = ST_FELL;
                        /* lying at rest on the floor; the impact stops the program */
                        x[4] = copysign(c->fall_angle, x[4]);
                        for (int64_t i = 5; i < nx; ++i) x[i] = 0.0;
                        if (running) { /* the fall test runs only while balancing */
                            running = 0;
                            signe_ax = (x[4] > 0) ? 1.0 : -1.0;
                        }
                        /* Sensors.impact: the shock saturates the accelerometer */
                        if (!c->ideal && have_start) {
                            const double hit = ((x[4] > 0) ? 1.0 : -1.0) * c->accel_range;
                            fa = hit;
                            if (c->imu_timed) ra = hit;
                        }
                    }
                }
            }
            u[0] = ap0;
            u[1] = ap1;
        }
        A->status[r] = status;
        A->n_events[r] = n_events;
        double *met = A->metrics + r * GEEROS_N_METRICS;
        met[MET_MAX_TILT] = mt, met[MET_T0] = t0, met[MET_T_REF] = t_ref;
        met[MET_LAST_LATE] = last_late, met[MET_SPEED_SQ] = speed_sq, met[MET_YAW_SQ] = yaw_sq;
        met[MET_RUN_COUNT] = (double)run_count, met[MET_PEAK_VOLTAGE] = peak;
        met[MET_SAT_COUNT] = (double)sat_count, met[MET_FALL_TIME] = fall_time;
    }
    (void)n;
}

/* The batch driver's shared state: the next robot to take, robots done. */
typedef struct {
    const geeros_fast_config *c;
    const geeros_fast_arrays *A;
    int64_t next, done, failed;
} batch;

/* A worker: takes robots one at a time until none is left (any order gives the same
   results: each robot's run depends on its own inputs and stream only). */
static void *worker(void *arg) {
    batch *b = (batch *)arg;
    const int64_t n = b->c->n;
    double *hist = malloc((size_t)(b->c->window + 1) * 2 * sizeof(double));
    if (hist == NULL) {
        __atomic_store_n(&b->failed, 1, __ATOMIC_SEQ_CST);
        return NULL;
    }
    for (;;) {
        const int64_t r = __atomic_fetch_add(&b->next, 1, __ATOMIC_SEQ_CST);
        if (r >= n) break;
        run_robot(b->c, b->A, r, hist);
        const int64_t done = __atomic_add_fetch(&b->done, 1, __ATOMIC_SEQ_CST);
        if (b->A->progress && (done % b->A->progress_every == 0 || done == n))
            b->A->progress(done, n);
    }
    free(hist);
    return NULL;
}

/* Runs every robot on c->threads threads (the calling one included). Returns 0, or -1 if
   memory or a thread could not be had (nothing is then guaranteed about the outputs). */
int64_t geeros_fast_run(const geeros_fast_config *c, const geeros_fast_arrays *A) {
    batch b = {c, A, 0, 0, 0};
    int64_t extra = (c->threads > 1 ? c->threads : 1) - 1;
    if (extra > c->n - 1) extra = c->n > 1 ? c->n - 1 : 0;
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
