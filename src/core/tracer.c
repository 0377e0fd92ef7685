/* tracer.c — the ray loop: one ray from the eye to its fate.
 *
 * Owns the initial state (NOTES.md: static observer, pt = 1), the orbit-plane
 * rotation of the planar frame, the step policy, the stop conditions (capture,
 * exact landing on r = R, the weak-field tail for a sky at infinity, step
 * budget, breakdowns) and the counters. Steppers only step (integrator.h).
 * Never allocates, never prints.
 */
#include <math.h>
#include <string.h>

#include "integrator.h"
#include "policy.h"

static const double PI = 3.14159265358979323846;

/* Global frame: more than this much phi in one step means the step cannot
 * resolve a pole passage (the H5 flow divides by sin^2 th). */
#define POLE_MAX_DPHI 1.0
/* Global frame: a ray that passed within asin(POLE_NEAR) of a pole and whose
 * orbit plane turned by more than POLE_MAX_TILT (exactly zero for the true
 * ray) is reported failed/pole rather than escaped with a wrong sky point. */
#define POLE_NEAR 0.1
#define POLE_MAX_TILT 1e-6
/* H3-domain failures away from capture: halve the step at most this often. */
#define MAX_SHRINKS 12
/* |H| beyond this (H = 0 exactly, pt = 1) means the ray broke down. */
#define H_BREAKDOWN 1.0
/* Rays decide between capture and escape inside this radius (r / rg). */
#define DECISION_R 3.0
/* Double-precision floor of the knife edge |b/b_c - 1|: b itself carries a few
 * roundings (exact.c, EXACT_KNIFE_EDGE), and errors grow ~1/delta there. */
#define KNIFE_FLOOR 1e-14
/* The H error measured at step ends underestimates the error inside a coarse
 * step; 3x the (already 3x conservative) estimate keeps coarse steps honest
 * (tests/unit/test_tracer.c, "a step that breaks a method"). */
#define KNIFE_SAFETY 3.0

static double dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

static void any_perpendicular(const double e[3], double out[3])
{
    /* cross e with the axis it is least aligned with */
    double ax[3] = {0, 0, 0};
    int k = fabs(e[0]) < fabs(e[1]) ? (fabs(e[0]) < fabs(e[2]) ? 0 : 2) : (fabs(e[1]) < fabs(e[2]) ? 1 : 2);
    ax[k] = 1;
    out[0] = e[1] * ax[2] - e[2] * ax[1];
    out[1] = e[2] * ax[0] - e[0] * ax[2];
    out[2] = e[0] * ax[1] - e[1] * ax[0];
    double n = sqrt(dot3(out, out));
    for (int i = 0; i < 3; i++)
        out[i] /= n;
}

/* Remaining swept angle from radius r to infinity of an outgoing ray with
 * impact parameter b: phi = int_0^w0 dw / sqrt(1 - w^2 + eps w^3), w0 = b/r,
 * eps = rg/b, expanded to second order in eps (w0 <= 1/SR_TAIL_K):
 *   asin w0 - (eps/2)(1/c + c - 2) + (3/8) eps^2 (w0^7/7 + 5 w0^9/18 + 35 w0^11/88),
 * c = sqrt(1 - w0^2). The dropped third-order term is below 1e-12 rad. */
static double weak_field_tail(double rg, double r, double b)
{
    if (b <= 0)
        return 0.0;
    double w = b / r, c = sqrt(1.0 - w * w), w2 = w * w, w7 = w2 * w2 * w2 * w;
    double first = 0.5 * (rg / b) * (1.0 / c + c - 2.0);
    double second = 0.375 * (rg / b) * (rg / b) * w7 * (1.0 / 7 + w2 * (5.0 / 18 + w2 * (35.0 / 88)));
    return asin(w) - first + second;
}

/* Base step for the current radius. hybrid: constant inside 4 rg, growing
 * with r outside (not symplectic where it varies: far out, rays do not wind),
 * shrinking inside the photon sphere with f^2, f = 1 - rg/r: there pr ~ 1/f
 * and the split flows H2, H3 each move r by ~ tau/f while r - rg ~ f, so a
 * step shrinking only with f would still be too coarse (measured: 1e-2 rad
 * errors from r = 1.01 rg). */
static double policy_step(const sr_integration *in, double rg, double r)
{
    if (in->step == SR_STEP_FIXED)
        return in->tau;
    double g = r > SR_HYBRID_NEAR * rg ? r / (SR_HYBRID_NEAR * rg) : 1.0;
    double f3 = 3.0 * (1.0 - rg / r); /* 1 on the photon sphere */
    return in->tau * g * (f3 < 1.0 ? f3 * f3 : 1.0);
}

typedef struct {
    const sr_integration *in;
    const struct sr_method_ops *ops;
    sr_system sys;
    sr_step_params par;
    sr_step_counts counts;
} loop_ctx;

static void phase_of(const loop_ctx *c, const double y[SR_DIM], double ph[SR_DIM])
{
    if (c->ops->to_phase)
        c->ops->to_phase(&c->sys, y, ph);
    else
        memcpy(ph, y, sizeof(double) * SR_DIM);
}

/* Total angular momentum |L| (planar: |pph|; global: sqrt(pth^2 + pph^2/sin^2 th)). */
static double angular_momentum(sr_frame frame, const double ph[SR_DIM])
{
    if (frame == SR_FRAME_PLANAR)
        return fabs(ph[SR_PPH]);
    double s = sin(ph[SR_TH]);
    return sqrt(ph[SR_PTH] * ph[SR_PTH] + ph[SR_PPH] * ph[SR_PPH] / (s * s));
}

/* Unit position vector of a phase state (planar: in the orbit plane e1, e2). */
static void unit_position(sr_frame frame, const double ph[SR_DIM], const double e1[3], const double e2[3],
                          double out[3])
{
    if (frame == SR_FRAME_PLANAR) {
        double c = cos(ph[SR_PH]), s = sin(ph[SR_PH]);
        for (int i = 0; i < 3; i++)
            out[i] = c * e1[i] + s * e2[i];
    } else {
        double st = sin(ph[SR_TH]);
        out[0] = st * cos(ph[SR_PH]);
        out[1] = st * sin(ph[SR_PH]);
        out[2] = cos(ph[SR_TH]);
    }
}

/* Unit vector along the angular motion, perpendicular to the position. */
static void unit_tangent(sr_frame frame, const double ph[SR_DIM], const double e1[3], const double e2[3],
                         double out[3])
{
    if (frame == SR_FRAME_PLANAR) {
        double c = cos(ph[SR_PH]), s = sin(ph[SR_PH]);
        for (int i = 0; i < 3; i++)
            out[i] = -s * e1[i] + c * e2[i]; /* pph < 0: the angle grows */
        return;
    }
    double th = ph[SR_TH], phi = ph[SR_PH], st = sin(th), ct = cos(th);
    double vth = -ph[SR_PTH], vph = -ph[SR_PPH] / st; /* r dth/ds * r, r sin th dph/ds * r */
    double that[3] = {ct * cos(phi), ct * sin(phi), -st}, phat[3] = {-sin(phi), cos(phi), 0};
    for (int i = 0; i < 3; i++)
        out[i] = vth * that[i] + vph * phat[i];
    double n = sqrt(dot3(out, out));
    if (n > 0)
        for (int i = 0; i < 3; i++)
            out[i] /= n;
}

static sr_ray_reason reason_of_step(sr_step_status st)
{
    switch (st) {
    case SR_STEP_H3_DOMAIN: return SR_REASON_STEP_TOO_LARGE;
    case SR_STEP_NO_CONVERGENCE: return SR_REASON_NO_CONVERGENCE;
    case SR_STEP_UNDERFLOW: return SR_REASON_STEP_UNDERFLOW;
    case SR_STEP_HORIZON: return SR_REASON_HORIZON;
    case SR_STEP_NON_FINITE:
    case SR_STEP_OK: break;
    }
    return SR_REASON_NON_FINITE;
}

static int state_finite(const double y[SR_DIM])
{
    for (int i = 0; i < SR_DIM; i++)
        if (!isfinite(y[i]))
            return 0;
    return 1;
}

/* Steps from y0 by exactly h (adaptive methods without error control). */
static sr_step_status exact_step(loop_ctx *c, const double y0[SR_DIM], double h, double y[SR_DIM])
{
    memcpy(y, y0, sizeof(double) * SR_DIM);
    double hh = h;
    return c->ops->step(&c->sys, &c->par, y, &hh, NULL, &c->counts);
}

/* A landing stops once the miss in r moves the sky point by less than this
 * (rad): far below any accuracy a ray can have, so the step is "exact". */
#define LAND_ANGLE_TOL 1e-15

/* The root in (0, 1) of the cubic Hermite interpolant of r over a step of
 * length h through (r0, v0) and (r1, v1), v = dr/ds; the linear guess if
 * the cubic is not monotone enough to solve. O(h^4) where the linear guess
 * is O(h^2): each Newton step on the step length costs a whole step of the
 * method, so a good first guess saves most of them. */
static double hermite_root(double r0, double v0, double r1, double v1, double h, double R)
{
    const double linear = (R - r0) / (r1 - r0), a = h * v0, b = h * v1;
    double t = linear;
    for (int it = 0; it < 8; it++) {
        double t2 = t * t, t3 = t2 * t;
        double p = (2 * t3 - 3 * t2 + 1) * r0 + (t3 - 2 * t2 + t) * a + (-2 * t3 + 3 * t2) * r1 + (t3 - t2) * b;
        double dp = (6 * t2 - 6 * t) * r0 + (3 * t2 - 4 * t + 1) * a + (-6 * t2 + 6 * t) * r1 + (3 * t2 - 2 * t) * b;
        if (!(dp > 0))
            break;
        double tn = t - (p - R) / dp;
        if (!(tn > 0 && tn < 1))
            break;
        if (fabs(tn - t) < 1e-15)
            return tn;
        t = tn;
    }
    return t > 0 && t < 1 ? t : linear;
}

/* dr/ds of a phase state: -f pr (NOTES.md). */
static double radial_speed(double rg, const double ph[SR_DIM]) { return -(1.0 - rg / ph[SR_R]) * ph[SR_PR]; }

/* Lands on r = R: finds h* in (0, h] with r(step(y0, h*)) = R by Newton on
 * the step length (dr/ds from the end state), bracketed by [lo, hi], from
 * the Hermite guess. The step map is smooth in h, so this converges in a
 * step or two. ph0, ph1: the phase states at the step's start and end. */
static sr_step_status land(loop_ctx *c, const double y0[SR_DIM], const double ph0[SR_DIM], double h,
                           const double ph1[SR_DIM], double R, double y[SR_DIM])
{
    double rg = c->sys.rg;
    double lo = 0, hi = h;
    double x = h * hermite_root(ph0[SR_R], radial_speed(rg, ph0), ph1[SR_R], radial_speed(rg, ph1), h, R);
    sr_step_status st = SR_STEP_OK;
    for (int it = 0; it < 30; it++) {
        st = exact_step(c, y0, x, y);
        if (st != SR_STEP_OK)
            return st;
        double ph[SR_DIM];
        phase_of(c, y, ph);
        double g = ph[SR_R] - R;
        double drds = radial_speed(rg, ph);
        double rate = angular_momentum(c->sys.frame, ph) / (ph[SR_R] * ph[SR_R]); /* angle per unit s */
        if (fabs(g) <= 4e-16 * R || (drds > 0 && rate * fabs(g) <= LAND_ANGLE_TOL * drds && fabs(g) <= 1e-9 * R))
            return SR_STEP_OK;
        if (g < 0)
            lo = x;
        else
            hi = x;
        double xn = drds > 0 ? x - g / drds : 0.5 * (lo + hi);
        if (!(xn > lo && xn < hi))
            xn = 0.5 * (lo + hi);
        if (xn == x)
            return SR_STEP_OK;
        x = xn;
    }
    return SR_STEP_OK;
}

/* Light turns around only where Schwarzschild allows it: a periapsis needs
 * b > b_c and lies outside the photon sphere, an apoapsis needs b > b_c and
 * lies inside it. A step that shows any other turn skipped over the truth
 * (e.g. reversed an outgoing ray with b < b_c near the horizon): it was too
 * large. Rays within the knife edge of b_c (the method's own H and L errors,
 * and at least TURN_DELTA_SLACK) are left to the knife-edge test. */
#define TURN_DELTA_SLACK 1e-6
static int impossible_turn(const loop_ctx *c, const double y[SR_DIM], int was_inward, double delta,
                           double slack)
{
    double ph[SR_DIM];
    phase_of(c, y, ph);
    int inward = ph[SR_PR] > 0;
    if (inward == was_inward || !(c->sys.rg > 0))
        return 0;
    if (delta < -slack)
        return 1; /* b < b_c: no turning point at all */
    if (delta < slack)
        return 0;
    double rp = SR_PHOTON_SPHERE * c->sys.rg;
    return was_inward ? ph[SR_R] < rp * (1 - TURN_DELTA_SLACK) : ph[SR_R] > rp * (1 + TURN_DELTA_SLACK);
}

static void finish_sky(sr_ray_result *out, double swept, const double e1[3], const double e2[3])
{
    out->status = SR_RAY_ESCAPED;
    out->swept = swept;
    double c = cos(swept), s = sin(swept);
    for (int i = 0; i < 3; i++)
        out->sky[i] = c * e1[i] + s * e2[i];
}

sr_status sr_trace_ray(const sr_integration *in, const sr_ray_setup *setup, sr_ray_result *out,
                       sr_state_fn on_state, void *ctx, sr_error *err)
{
    memset(out, 0, sizeof *out);
    out->delta = NAN;
    out->swept = NAN;
    out->sky[0] = out->sky[1] = out->sky[2] = NAN;
    const double rg = setup->rg, R = setup->sky_radius;
    const double *P = setup->position;
    double r0 = sqrt(dot3(P, P));
    if (!in->method)
        return sr_fail_rule(err, SR_ERR_RULE, "integrator.method", "integrator.method is not set", "%s", "");
    if (!(rg >= 0 && isfinite(rg)))
        return sr_fail_range(err, "rg", 0, INFINITY, 0, "rg must be finite and >= 0 (got %g)", rg);
    if (!(r0 > rg && isfinite(r0)))
        return sr_fail_rule(err, SR_ERR_RULE, "observer.r", "observer.r must be greater than rg", " (%g <= %g)", r0,
                            rg);
    if (!(R > r0))
        return sr_fail_rule(err, SR_ERR_RULE, "sky.radius", "sky.radius must exceed observer.r", " (%g <= %g)", R, r0);
    if (!(in->method->frames & (1u << in->frame)))
        return sr_fail(err, SR_ERR_RULE, "integrator.frame", "method %s does not support frame %s", in->method->name,
                       sr_frame_name(in->frame)); /* sr_integration_validate states the rule */

    /* The orbit plane: e1 along the eye's position, e2 along the direction's
     * part perpendicular to it; the ray moves from e1 toward e2. */
    double d[3], e1[3], e2[3];
    double dn = sqrt(dot3(setup->direction, setup->direction));
    if (!(dn > 0 && isfinite(dn)))
        return sr_fail_rule(err, SR_ERR_RULE, "direction", "the ray direction must be a non-zero finite vector", "%s", "");
    for (int i = 0; i < 3; i++) {
        d[i] = setup->direction[i] / dn;
        e1[i] = P[i] / r0;
    }
    double n_r = dot3(d, e1);
    for (int i = 0; i < 3; i++)
        e2[i] = d[i] - n_r * e1[i];
    double n_perp = sqrt(dot3(e2, e2));
    if (n_perp > 1e-300)
        for (int i = 0; i < 3; i++)
            e2[i] /= n_perp;
    else
        any_perpendicular(e1, e2);

    const double f0 = 1.0 - rg / r0;
    out->b = r0 * n_perp / sqrt(f0);
    out->r_min = r0;
    if (rg > 0)
        out->delta = out->b / (SR_CRITICAL_B * rg) - 1.0;

    /* Model only what the scene needs: no hole means straight lines, and the
     * closed form needs no steps at all. */
    if (rg == 0 || (in->method->flags & SR_METHOD_CLOSED_FORM)) {
        double swept;
        sr_ray_status st = sr_exact_swept(rg, r0, R, out->b, n_r >= 0, &swept);
        out->r_min = NAN; /* not computed by the closed form */
        out->status = st;
        if (st == SR_RAY_ESCAPED) {
            finish_sky(out, swept, e1, e2);
            out->reason = isinf(R) ? SR_REASON_TAIL : SR_REASON_SKY;
        } else {
            out->reason = st == SR_RAY_CAPTURED ? SR_REASON_PHOTON_SPHERE : SR_REASON_KNIFE_EDGE;
        }
        return SR_OK;
    }

    loop_ctx c = {.in = in, .ops = in->method->ops, .sys = {in->frame, rg}};
    c.par.tolerance = in->tolerance;
    c.par.iteration_tolerance = in->iteration_tolerance;
    c.par.max_iterations = in->max_iterations;
    const sr_frame frame = in->frame;

    /* Initial state (NOTES.md): pt = 1, pr = -n_r/f, pth = -r n_th/sqrt f,
     * pph = -r sin th n_ph/sqrt f; planar: the orbit plane is the equator. */
    double ph[SR_DIM] = {0};
    ph[SR_R] = r0;
    ph[SR_PT] = 1.0;
    ph[SR_PR] = -n_r / f0;
    if (frame == SR_FRAME_PLANAR) {
        ph[SR_TH] = PI / 2;
        ph[SR_PH] = 0;
        ph[SR_PPH] = -r0 * n_perp / sqrt(f0);
    } else {
        double th = acos(e1[2] < -1 ? -1 : e1[2] > 1 ? 1 : e1[2]), phi = atan2(e1[1], e1[0]);
        double st = sin(th);
        double that[3] = {cos(th) * cos(phi), cos(th) * sin(phi), -st}, phat[3] = {-sin(phi), cos(phi), 0};
        ph[SR_TH] = th;
        ph[SR_PH] = phi;
        ph[SR_PTH] = -r0 * dot3(d, that) / sqrt(f0);
        ph[SR_PPH] = -r0 * st * dot3(d, phat) / sqrt(f0);
        if (!(st > 1e-12)) {
            out->status = SR_RAY_FAILED;
            out->reason = SR_REASON_POLE;
            return SR_OK;
        }
    }
    const double L0 = angular_momentum(frame, ph);
    const double normal0[3] = {e1[1] * e2[2] - e1[2] * e2[1], e1[2] * e2[0] - e1[0] * e2[2],
                               e1[0] * e2[1] - e1[1] * e2[0]};
    double tilt = 0, sin_min = 1;
    double y[SR_DIM], yprev[SR_DIM];
    if (c.ops->to_native)
        c.ops->to_native(&c.sys, ph, y);
    else
        memcpy(y, ph, sizeof y);

    double H = sr_hamiltonian(&c.sys, ph);
    /* What decides a fate happens near the photon sphere: the knife-edge
     * test below uses H and L errors inside DECISION_R only. */
    double h_max = fabs(H), h_near = r0 < DECISION_R * rg ? fabs(H) : 0, l_drift = 0, s = 0, swept = 0;
    double pos[3], pos_prev[3] = {0, 0, 0};
    unit_position(frame, ph, e1, e2, pos);
    const int adaptive = (in->method->flags & SR_METHOD_ADAPTIVE) != 0;
    double h_next = in->tau;
    long steps = 0;
    sr_ray_status status = SR_RAY_MAX_STEPS;
    sr_ray_reason reason = SR_REASON_STEP_LIMIT;
    int emit = on_state != NULL;
    const int track_pos = frame == SR_FRAME_GLOBAL || emit;

#define EMIT()                                                                                     \
    do {                                                                                           \
        if (emit) {                                                                                \
            sr_ray_state rs = {steps, s, ph[SR_R], swept, ph[SR_R] * pos[0], ph[SR_R] * pos[1],   \
                               ph[SR_R] * pos[2], H};                                              \
            if (on_state(ctx, &rs))                                                                \
                emit = 0;                                                                          \
        }                                                                                          \
    } while (0)

    EMIT();
    for (;;) {
        double r = ph[SR_R];
        int inward = ph[SR_PR] > 0; /* dr/ds = -f pr */
        if (r < SR_PHOTON_SPHERE * rg && inward) {
            status = SR_RAY_CAPTURED;
            reason = SR_REASON_PHOTON_SPHERE;
            break;
        }
        double b_now = angular_momentum(frame, ph) / ph[SR_PT];
        if (!inward && isinf(R) && r >= fmax(SR_TAIL_K * b_now, SR_TAIL_MIN_R * rg)) {
            double tangent[3], b = b_now;
            unit_tangent(frame, ph, e1, e2, tangent);
            unit_position(frame, ph, e1, e2, pos);
            double t = weak_field_tail(rg, r, b), ct = cos(t), st = sin(t);
            out->status = SR_RAY_ESCAPED;
            out->swept = swept + t;
            for (int i = 0; i < 3; i++)
                out->sky[i] = ct * pos[i] + st * tangent[i];
            status = SR_RAY_ESCAPED;
            reason = SR_REASON_TAIL;
            break;
        }
        if (steps >= in->max_steps)
            break;

        double h = adaptive ? h_next : policy_step(in, rg, r);
        memcpy(yprev, y, sizeof y);
        sr_step_status st;
        int shrinks = 0;
        for (;;) {
            st = c.ops->step(&c.sys, &c.par, y, &h, adaptive ? &h_next : NULL, &c.counts);
            double slack = fmax(TURN_DELTA_SLACK,
                                KNIFE_FLOOR + KNIFE_SAFETY * (fmax(h_near, fabs(H)) + l_drift));
            if (st == SR_STEP_OK && impossible_turn(&c, y, inward, out->delta, slack))
                st = SR_STEP_H3_DOMAIN; /* the same remedy: the step was too large */
            if (st != SR_STEP_H3_DOMAIN || shrinks >= MAX_SHRINKS)
                break;
            /* k <= 0: captured inside the photon sphere moving inward (the
             * loop top catches that), else a step too large: shrink it. */
            memcpy(y, yprev, sizeof y);
            h *= 0.5;
            shrinks++;
            c.counts.rejected++;
        }
        if (st != SR_STEP_OK) {
            status = SR_RAY_FAILED;
            reason = reason_of_step(st);
            break;
        }
        double ph_new[SR_DIM];
        phase_of(&c, y, ph_new);
        if (!state_finite(ph_new)) {
            status = SR_RAY_FAILED;
            reason = SR_REASON_NON_FINITE;
            break;
        }
        if (frame == SR_FRAME_GLOBAL && fabs(ph_new[SR_PH] - ph[SR_PH]) > POLE_MAX_DPHI &&
            fmin(fabs(sin(ph[SR_TH])), fabs(sin(ph_new[SR_TH]))) < POLE_NEAR) {
            status = SR_RAY_FAILED;
            reason = SR_REASON_POLE;
            break;
        }
        int landed = 0;
        if (ph_new[SR_PR] < 0 && ph_new[SR_R] >= R) {
            /* Crossed the sky sphere outward: redo this step to land on r = R. */
            st = land(&c, yprev, ph, h, ph_new, R, y);
            if (st != SR_STEP_OK) {
                status = SR_RAY_FAILED;
                reason = reason_of_step(st);
                break;
            }
            phase_of(&c, y, ph_new);
            landed = 1;
        }
        memcpy(ph, ph_new, sizeof ph);
        steps++;
        s += h;
        if (track_pos) { /* planar rays need positions only at the end */
            memcpy(pos_prev, pos, sizeof pos);
            unit_position(frame, ph, e1, e2, pos);
        }
        if (frame == SR_FRAME_PLANAR) {
            swept = ph[SR_PH];
        } else {
            double cr[3] = {pos_prev[1] * pos[2] - pos_prev[2] * pos[1], pos_prev[2] * pos[0] - pos_prev[0] * pos[2],
                            pos_prev[0] * pos[1] - pos_prev[1] * pos[0]};
            swept += atan2(sqrt(dot3(cr, cr)), dot3(pos_prev, pos));
        }
        H = sr_hamiltonian(&c.sys, ph);
        if (fabs(H) > h_max)
            h_max = fabs(H);
        if (frame == SR_FRAME_GLOBAL) {
            double tg[3], nn[3];
            unit_tangent(frame, ph, e1, e2, tg);
            nn[0] = pos[1] * tg[2] - pos[2] * tg[1];
            nn[1] = pos[2] * tg[0] - pos[0] * tg[2];
            nn[2] = pos[0] * tg[1] - pos[1] * tg[0];
            double cr[3] = {nn[1] * normal0[2] - nn[2] * normal0[1], nn[2] * normal0[0] - nn[0] * normal0[2],
                            nn[0] * normal0[1] - nn[1] * normal0[0]};
            tilt = fmax(tilt, atan2(sqrt(dot3(cr, cr)), dot3(nn, normal0)));
            sin_min = fmin(sin_min, fabs(sin(ph[SR_TH])));
        }
        if (ph[SR_R] < DECISION_R * rg || r < DECISION_R * rg) { /* this step ended or began there */
            double ld = L0 > 0 ? fabs(angular_momentum(frame, ph) - L0) / L0 : 0;
            h_near = fmax(h_near, fabs(H));
            l_drift = fmax(l_drift, ld);
        }
        if (ph[SR_R] < out->r_min)
            out->r_min = ph[SR_R];
        EMIT();
        if (landed) {
            unit_position(frame, ph, e1, e2, pos);
            status = SR_RAY_ESCAPED;
            reason = SR_REASON_SKY;
            out->swept = swept;
            for (int i = 0; i < 3; i++)
                out->sky[i] = pos[i];
            break;
        }
    }
#undef EMIT

    /* A fate is only as good as the conserved quantities that decide it:
     * near b_c an error dH or dL/L moves the effective delta by about as
     * much (at r = 1.5 rg, H = eps shifts delta by about eps/3), so a ray
     * within a few times that of the knife edge is undecided. */
    if ((status == SR_RAY_ESCAPED || status == SR_RAY_CAPTURED) && rg > 0) {
        double knife = KNIFE_FLOOR + KNIFE_SAFETY * (h_near + l_drift);
        if (fabs(out->delta) < knife) {
            status = SR_RAY_UNDECIDED;
            reason = SR_REASON_KNIFE_EDGE;
        }
    }
    /* H = 0 exactly and its terms are O(1) with pt = 1: an |H| above
     * H_BREAKDOWN is not a large error but a broken ray (rk4 at tau ~ 5
     * reached 1e145 and still "escaped"), whatever its fate looked like. */
    if (status == SR_RAY_ESCAPED && !(h_max <= H_BREAKDOWN)) {
        status = SR_RAY_FAILED;
        reason = SR_REASON_STEP_TOO_LARGE;
    }
    if (status == SR_RAY_ESCAPED && sin_min < POLE_NEAR && tilt > POLE_MAX_TILT) {
        status = SR_RAY_FAILED;
        reason = SR_REASON_POLE;
    }
    if (status != SR_RAY_ESCAPED) {
        out->sky[0] = out->sky[1] = out->sky[2] = NAN;
        out->swept = status == SR_RAY_CAPTURED || status == SR_RAY_UNDECIDED ? swept : NAN;
    }
    out->status = status;
    out->reason = reason;
    out->steps = steps;
    out->evaluations = c.counts.evaluations;
    out->iterations = c.counts.iterations;
    out->rejected = c.counts.rejected;
    out->h_max = h_max;
    out->h_final = H;
    return SR_OK;
}

const char *sr_ray_status_name(sr_ray_status s)
{
    switch (s) {
    case SR_RAY_ESCAPED: return "escaped";
    case SR_RAY_CAPTURED: return "captured";
    case SR_RAY_MAX_STEPS: return "max_steps";
    case SR_RAY_FAILED: return "failed";
    case SR_RAY_UNDECIDED: return "undecided";
    }
    return "unknown";
}

const char *sr_ray_reason_name(sr_ray_reason r)
{
    switch (r) {
    case SR_REASON_NONE: return "none";
    case SR_REASON_SKY: return "sky";
    case SR_REASON_TAIL: return "tail";
    case SR_REASON_PHOTON_SPHERE: return "photon_sphere";
    case SR_REASON_HORIZON: return "horizon";
    case SR_REASON_POLE: return "pole";
    case SR_REASON_STEP_TOO_LARGE: return "step_too_large";
    case SR_REASON_NON_FINITE: return "non_finite";
    case SR_REASON_NO_CONVERGENCE: return "no_convergence";
    case SR_REASON_STEP_UNDERFLOW: return "step_underflow";
    case SR_REASON_KNIFE_EDGE: return "knife_edge";
    case SR_REASON_STEP_LIMIT: return "max_steps";
    }
    return "unknown";
}
