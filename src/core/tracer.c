/* tracer.c — the ray loop: one ray from the eye to its fate.
 *
 * Owns the initial state (a static observer, pt = 1), the orbit-plane
 * rotation of the planar frame, the stop conditions (capture, exact landing
 * on r = R, the weak-field tail for a sky at infinity, step budget,
 * breakdowns), what a ray observes on its way and the counters. Steppers
 * only step (integrator.h); step sizes are step_control.h's. The loop is
 * read in sr_trace_ray: start, then step with control, observe, until a
 * fate; then classify it (docs/physics.md, §7 The ray loop).
 * Never allocates, never prints.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "integrator.h"
#include "policy.h"
#include "step_control.h"

static const double PI = 3.14159265358979323846;

/* Global frame: more than this much phi in one step means the step cannot
 * resolve a pole passage (the H5 flow divides by sin^2 th). */
#define POLE_MAX_DPHI 1.0
/* Global frame: a ray that passed within asin(POLE_NEAR) of a pole and whose
 * orbit plane turned by more than POLE_MAX_TILT (exactly zero for the true
 * ray) is reported failed/pole rather than escaped with a wrong sky point. */
#define POLE_NEAR 0.1
#define POLE_MAX_TILT 1e-6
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

static void phase_of(const sr_stepper *c, const double y[SR_DIM], double ph[SR_DIM])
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
static sr_step_status exact_step(sr_stepper *c, const double y0[SR_DIM], double h, double y[SR_DIM])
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

/* dr/ds of a phase state: -f pr (docs/physics.md, §2). */
static double radial_speed(double rg, const double ph[SR_DIM]) { return -(1.0 - rg / ph[SR_R]) * ph[SR_PR]; }

/* Lands on r = R: finds h* in (0, h] with r(step(y0, h*)) = R by Newton on
 * the step length (dr/ds from the end state), bracketed by [lo, hi], from
 * the Hermite guess. The step map is smooth in h, so this converges in a
 * step or two. ph0, ph1: the phase states at the step's start and end. */
static sr_step_status land(sr_stepper *c, const double y0[SR_DIM], const double ph0[SR_DIM], double h,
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

static void finish_sky(sr_ray_result *out, double swept, const double e1[3], const double e2[3])
{
    out->status = SR_RAY_ESCAPED;
    out->swept = swept;
    double c = cos(swept), s = sin(swept);
    for (int i = 0; i < 3; i++)
        out->sky[i] = c * e1[i] + s * e2[i];
}

/* The knife edge's half-width in delta: the floor plus what an H error h
 * and an L drift l make of it (near b_c, H = eps at r = 1.5 rg shifts delta
 * by about eps/3, and dL/L by about as much). */
static double knife_width(double h, double l)
{
    return KNIFE_FLOOR + KNIFE_SAFETY * (h + l);
}

/* One ray in flight: what the steps of the loop share. */
typedef struct {
    const sr_integration *in;
    sr_stepper stepper; /* the method bound to this ray, and its counts */
    sr_step_control control;
    sr_ray_result *out;   /* b, delta and r_min as it goes; sky and swept of an escape */
    sr_state_fn on_state; /* NULL: nothing (more) to record */
    void *ctx;
    /* the eye and the orbit plane: e1 along the eye's position, e2 along the
     * direction's part perpendicular to it; the ray moves from e1 toward e2 */
    double r0, R, d[3], n_r, n_perp, e1[3], e2[3];
    double L0, normal0[3]; /* |L| and the orbit normal at the start */
    /* the state: in the method's variables, canonical, the unit position
     * (kept up to date when track_pos: frame global or states recorded) */
    double y[SR_DIM], ph[SR_DIM], pos[3];
    int track_pos;
    long steps;
    double s, swept, H; /* affine length, swept angle, H now */
    /* observed: max |H|; inside DECISION_R, max |H| and max |dL|/L; global
     * frame: the orbit plane's largest tilt and the least |sin th| */
    double h_max, h_near, l_drift, tilt, sin_min;
    sr_ray_status status; /* the fate, once end_ray gave it */
    sr_ray_reason reason;
    /* plane crossings (setup.plane_crossings): planar, the next crossing's
     * in-plane angle (they come every pi); global, the side of z = 0 */
    int crossings;
    double psi_next;
    int above;
    double keep_until_r;
} ray;

/* Ends the ray with a fate; returns 1 (the loop stops). */
static int end_ray(ray *r, sr_ray_status status, sr_ray_reason reason)
{
    r->status = status;
    r->reason = reason;
    return 1;
}

/* The setup's rules, in this order; the first one broken is the error. */
static sr_status validate(const sr_integration *in, const sr_ray_setup *setup, sr_error *err)
{
    const double rg = setup->rg, R = setup->sky_radius;
    const double *P = setup->position;
    double r0 = sqrt(dot3(P, P));
    if (!in->method)
        return sr_fail_rule(err, SR_ERR_RULE, "integrator.method", "integrator.method is not set", "%s", "");
    if (!(rg >= 0 && isfinite(rg)))
        return sr_fail_range(err, "rg", 0, INFINITY, 0, "and finite", "%g", rg);
    if (!(r0 > rg && isfinite(r0)))
    {
        char rule[96];
        snprintf(rule, sizeof rule, "observer.r must be greater than rg = %g", rg);
        return sr_fail_rule(err, SR_ERR_RULE, "observer.r", rule, "%g", r0);
    }
    if (!(R > r0))
        return sr_fail_rule(err, SR_ERR_RULE, "sky.radius", "sky.radius must exceed observer.r", " (%g <= %g)", R, r0);
    if (!(in->method->frames & (1u << in->frame)))
        return sr_fail(err, SR_ERR_RULE, "integrator.frame", "method %s does not support frame %s", in->method->name,
                       sr_frame_name(in->frame)); /* sr_integration_validate states the rule */
    double dn = sqrt(dot3(setup->direction, setup->direction));
    if (!(dn > 0 && isfinite(dn)))
        return sr_fail_rule(err, SR_ERR_RULE, "direction", "the ray direction must be a non-zero finite vector", "%s", "");
    return SR_OK;
}

/* Start: the setup validated, the orbit plane, b and delta, the method
 * bound to the ray. */
static sr_status start(ray *r, const sr_integration *in, const sr_ray_setup *setup, sr_ray_result *out,
                       sr_error *err)
{
    memset(out, 0, sizeof *out);
    out->delta = NAN;
    out->swept = NAN;
    out->sky[0] = out->sky[1] = out->sky[2] = NAN;
    sr_status st = validate(in, setup, err);
    if (st != SR_OK)
        return st;
    const double rg = setup->rg, *P = setup->position;
    r->in = in;
    r->out = out;
    r->stepper = (sr_stepper){.ops = in->method->ops, .sys = {in->frame, rg}};
    r->stepper.par.tolerance = in->tolerance;
    r->stepper.par.iteration_tolerance = in->iteration_tolerance;
    r->stepper.par.max_iterations = in->max_iterations;
    r->R = setup->sky_radius;
    r->r0 = sqrt(dot3(P, P));
    double dn = sqrt(dot3(setup->direction, setup->direction));
    for (int i = 0; i < 3; i++) {
        r->d[i] = setup->direction[i] / dn;
        r->e1[i] = P[i] / r->r0;
    }
    r->n_r = dot3(r->d, r->e1);
    for (int i = 0; i < 3; i++)
        r->e2[i] = r->d[i] - r->n_r * r->e1[i];
    r->n_perp = sqrt(dot3(r->e2, r->e2));
    if (r->n_perp > 1e-300)
        for (int i = 0; i < 3; i++)
            r->e2[i] /= r->n_perp;
    else
        any_perpendicular(r->e1, r->e2);

    r->crossings = setup->plane_crossings != 0 && rg > 0;
    r->keep_until_r = setup->keep_until_r;
    out->b = r->r0 * r->n_perp / sqrt(1.0 - rg / r->r0);
    out->r_min = r->r0;
    if (rg > 0)
        out->delta = out->b / (SR_CRITICAL_B * rg) - 1.0;
    return SR_OK;
}

/* Model only what the scene needs: no hole means straight lines, and the
 * closed form needs no steps at all. Returns 1 if it answered the ray. */
static int closed_form(ray *r)
{
    const double rg = r->stepper.sys.rg;
    if (!(rg == 0 || (r->in->method->flags & SR_METHOD_CLOSED_FORM)))
        return 0;
    sr_ray_result *out = r->out;
    double swept;
    sr_ray_status st = sr_exact_swept(rg, r->r0, r->R, out->b, r->n_r >= 0, &swept);
    out->r_min = NAN; /* not computed by the closed form */
    out->status = st;
    out->error_estimate = st == SR_RAY_UNDECIDED ? NAN : 0.0; /* the reference itself */
    if (st == SR_RAY_ESCAPED) {
        finish_sky(out, swept, r->e1, r->e2);
        out->reason = isinf(r->R) ? SR_REASON_TAIL : SR_REASON_SKY;
    } else {
        out->reason = st == SR_RAY_CAPTURED ? SR_REASON_PHOTON_SPHERE : SR_REASON_KNIFE_EDGE;
    }
    if (r->crossings && st != SR_RAY_UNDECIDED) {
        double psi0 = sr_plane_first_crossing(r->e1[2], r->e2[2]), psi[SR_MAX_CROSSINGS], rr[SR_MAX_CROSSINGS];
        int n = isnan(psi0) ? 0
                            : sr_exact_crossings(rg, r->r0, r->R, out->b, r->n_r >= 0, psi0, SR_MAX_CROSSINGS, psi, rr);
        for (int k = 0; k < n; k++)
            out->crossing[k] = (sr_crossing){psi[k], rr[k]};
        out->n_crossings = n > 0 ? n : 0;
    }
    return 1;
}

/* The initial state: pt = 1, pr = -n_r/f, pth = -r n_th/sqrt f, pph =
 * -r sin th n_ph/sqrt f (docs/physics.md, §7 The ray loop); planar: the
 * orbit plane is the equator. Then what the loop observes starts from it.
 * Returns 1 if the ray ends here (global frame: an eye on a pole). */
static int initial_state(ray *r, sr_state_fn on_state, void *ctx)
{
    const sr_frame frame = r->stepper.sys.frame;
    const double rg = r->stepper.sys.rg, r0 = r->r0, f0 = 1.0 - rg / r0;
    double *ph = r->ph;
    memset(ph, 0, sizeof r->ph);
    ph[SR_R] = r0;
    ph[SR_PT] = 1.0;
    ph[SR_PR] = -r->n_r / f0;
    if (frame == SR_FRAME_PLANAR) {
        ph[SR_TH] = PI / 2;
        ph[SR_PH] = 0;
        ph[SR_PPH] = -r0 * r->n_perp / sqrt(f0);
    } else {
        const double *e1 = r->e1;
        double th = acos(e1[2] < -1 ? -1 : e1[2] > 1 ? 1 : e1[2]), phi = atan2(e1[1], e1[0]);
        double st = sin(th);
        double that[3] = {cos(th) * cos(phi), cos(th) * sin(phi), -st}, phat[3] = {-sin(phi), cos(phi), 0};
        ph[SR_TH] = th;
        ph[SR_PH] = phi;
        ph[SR_PTH] = -r0 * dot3(r->d, that) / sqrt(f0);
        ph[SR_PPH] = -r0 * st * dot3(r->d, phat) / sqrt(f0);
        if (!(st > 1e-12)) {
            r->out->status = SR_RAY_FAILED;
            r->out->reason = SR_REASON_POLE;
            return 1;
        }
    }
    const double *e1 = r->e1, *e2 = r->e2;
    r->L0 = angular_momentum(frame, ph);
    r->normal0[0] = e1[1] * e2[2] - e1[2] * e2[1];
    r->normal0[1] = e1[2] * e2[0] - e1[0] * e2[2];
    r->normal0[2] = e1[0] * e2[1] - e1[1] * e2[0];
    r->tilt = 0;
    r->sin_min = 1;
    if (r->stepper.ops->to_native)
        r->stepper.ops->to_native(&r->stepper.sys, ph, r->y);
    else
        memcpy(r->y, ph, sizeof r->y);

    r->H = sr_hamiltonian(&r->stepper.sys, ph);
    /* What decides a fate happens near the photon sphere: the knife-edge
     * test uses H and L errors inside DECISION_R only. */
    r->h_max = fabs(r->H);
    r->h_near = r0 < DECISION_R * rg ? fabs(r->H) : 0;
    r->l_drift = 0;
    r->s = 0;
    r->swept = 0;
    unit_position(frame, ph, e1, e2, r->pos);
    sr_control_start(&r->control, r->in, rg);
    r->steps = 0;
    r->on_state = on_state;
    r->ctx = ctx;
    r->track_pos = frame == SR_FRAME_GLOBAL || on_state != NULL;
    if (r->crossings) {
        r->psi_next = sr_plane_first_crossing(e1[2], e2[2]);
        r->above = e1[2] > 0 || (e1[2] == 0 && e2[2] > 0);
        if (frame == SR_FRAME_PLANAR && isnan(r->psi_next))
            r->crossings = 0;
    }
    return 0;
}

/* Hands the state to the caller's recorder, until it says stop. */
static inline void record(ray *r)
{
    if (!r->on_state)
        return;
    const double rr = r->ph[SR_R];
    sr_ray_state rs = {r->steps, r->s, rr, r->swept, rr * r->pos[0], rr * r->pos[1], rr * r->pos[2], r->H};
    if (r->on_state(r->ctx, &rs))
        r->on_state = NULL;
}

/* The fates decided before a step: captured (inside the photon sphere moving
 * inward), escaped to a sky at infinity (outgoing beyond the tail radius:
 * the weak-field tail adds the rest of the swept angle), the step budget
 * spent. Returns 1 if the ray ended. */
static int fate_before_step(ray *r)
{
    const double rg = r->stepper.sys.rg, rr = r->ph[SR_R];
    const sr_frame frame = r->stepper.sys.frame;
    int inward = r->ph[SR_PR] > 0; /* dr/ds = -f pr */
    if (rr < SR_PHOTON_SPHERE * rg && inward)
        return end_ray(r, SR_RAY_CAPTURED, SR_REASON_PHOTON_SPHERE);
    double b = angular_momentum(frame, r->ph) / r->ph[SR_PT];
    if (!inward && isinf(r->R) && rr >= fmax(fmax(SR_TAIL_K * b, SR_TAIL_MIN_R * rg), r->keep_until_r)) {
        double tangent[3];
        unit_tangent(frame, r->ph, r->e1, r->e2, tangent);
        unit_position(frame, r->ph, r->e1, r->e2, r->pos);
        double t = weak_field_tail(rg, rr, b), ct = cos(t), st = sin(t);
        r->out->swept = r->swept + t;
        for (int i = 0; i < 3; i++)
            r->out->sky[i] = ct * r->pos[i] + st * tangent[i];
        return end_ray(r, SR_RAY_ESCAPED, SR_REASON_TAIL);
    }
    if (r->steps >= r->in->max_steps)
        return end_ray(r, SR_RAY_MAX_STEPS, SR_REASON_STEP_LIMIT);
    return 0;
}

/* Light turns around only where Schwarzschild allows it: a periapsis needs
 * b > b_c and lies outside the photon sphere, an apoapsis needs b > b_c and
 * lies inside it. A step that shows any other turn skipped over the truth
 * (e.g. reversed an outgoing ray with b < b_c near the horizon): it was too
 * large. Rays within the knife edge of b_c (the method's own H and L errors,
 * and at least TURN_DELTA_SLACK) are left to the knife-edge test. */
#define TURN_DELTA_SLACK 1e-6
static int impossible_turn(const ray *r, const double y[SR_DIM], int was_inward)
{
    const sr_stepper *c = &r->stepper;
    const double delta = r->out->delta;
    double ph[SR_DIM];
    phase_of(c, y, ph);
    int inward = ph[SR_PR] > 0;
    if (inward == was_inward || !(c->sys.rg > 0))
        return 0;
    /* the knife edge as the ray knows it so far */
    double slack = fmax(TURN_DELTA_SLACK, knife_width(fmax(r->h_near, fabs(r->H)), r->l_drift));
    if (delta < -slack)
        return 1; /* b < b_c: no turning point at all */
    if (delta < slack)
        return 0;
    double rp = SR_PHOTON_SPHERE * c->sys.rg;
    return was_inward ? ph[SR_R] < rp * (1 - TURN_DELTA_SLACK) : ph[SR_R] > rp * (1 + TURN_DELTA_SLACK);
}

/* What step control asks the ray loop after a step: did it show a turn the
 * metric forbids? */
typedef struct {
    const ray *r;
    int was_inward;
} turn_check;

static int turn_forbidden(const void *ctx, const double y[SR_DIM])
{
    const turn_check *tc = ctx;
    return impossible_turn(tc->r, y, tc->was_inward);
}

/* Lands on the plane z = 0 within the step from y0 (phase ph0) to ph1:
 * the step length x in (0, h] whose end lies on it, by Newton on x
 * (planar: the in-plane angle reaches target, at rate |pph| / r^2; global:
 * cos th reaches 0, at rate sin th pth / r^2), bracketed, from the linear
 * guess. The state there goes to y; the ray's own state is not touched, so
 * a ray traces the same path with or without a disk. */
static sr_step_status land_on_plane(sr_stepper *c, const double y0[SR_DIM], const double ph0[SR_DIM], double h,
                                    const double ph1[SR_DIM], double target, double y[SR_DIM], double ph[SR_DIM])
{
    const int planar = c->sys.frame == SR_FRAME_PLANAR;
    const double g0 = planar ? ph0[SR_PH] - target : cos(ph0[SR_TH]);
    const double g1 = planar ? ph1[SR_PH] - target : cos(ph1[SR_TH]);
    double lo = 0, hi = h, x = g1 != g0 ? h * g0 / (g0 - g1) : 0.5 * h;
    if (!(x > 0 && x <= h))
        x = 0.5 * h;
    for (int it = 0; it < 40; it++) {
        sr_step_status st = exact_step(c, y0, x, y);
        if (st != SR_STEP_OK)
            return st;
        phase_of(c, y, ph);
        const double rr = ph[SR_R];
        double g, rate;
        if (planar) {
            g = ph[SR_PH] - target;
            rate = fabs(ph[SR_PPH]) / (rr * rr);
        } else {
            g = cos(ph[SR_TH]);
            rate = sin(ph[SR_TH]) * ph[SR_PTH] / (rr * rr);
        }
        if (fabs(g) <= 2e-16 * (planar ? fmax(1.0, fabs(target)) : 1.0))
            return SR_STEP_OK;
        if ((g < 0) == (g0 < 0))
            lo = x;
        else
            hi = x;
        double xn = rate != 0 ? x - g / rate : 0.5 * (lo + hi);
        if (!(xn > lo && xn < hi))
            xn = 0.5 * (lo + hi);
        if (xn == x || hi - lo <= 1e-16 * h)
            return SR_STEP_OK;
        x = xn;
    }
    return SR_STEP_OK;
}

/* The crossings of z = 0 within the step from y0 (phase ph0) to the state
 * the ray now holds (ph1), appended to the result. */
/* A crossing after the ray's end by the capture rule (inside the photon
 * sphere moving inward, within the step that got there) is not the ray's:
 * exact ends the ray at the same place. */
static int past_capture(const ray *r, const double ph[SR_DIM])
{
    return ph[SR_R] < SR_PHOTON_SPHERE * r->stepper.sys.rg && ph[SR_PR] > 0;
}

static void find_crossings(ray *r, const double y0[SR_DIM], const double ph0[SR_DIM], double h,
                           const double ph1[SR_DIM])
{
    sr_ray_result *out = r->out;
    double y[SR_DIM], ph[SR_DIM];
    if (r->stepper.sys.frame == SR_FRAME_PLANAR) {
        while (r->psi_next <= ph1[SR_PH] && out->n_crossings < SR_MAX_CROSSINGS) {
            if (land_on_plane(&r->stepper, y0, ph0, h, ph1, r->psi_next, y, ph) != SR_STEP_OK)
                ph[SR_R] = NAN;
            else if (past_capture(r, ph))
                return;
            out->crossing[out->n_crossings++] = (sr_crossing){r->psi_next, ph[SR_R]};
            r->psi_next += PI;
        }
        return;
    }
    const int above = cos(ph1[SR_TH]) > 0;
    if (above == r->above || out->n_crossings >= SR_MAX_CROSSINGS)
        return;
    r->above = above;
    if (land_on_plane(&r->stepper, y0, ph0, h, ph1, 0.0, y, ph) != SR_STEP_OK)
        ph[SR_R] = NAN;
    else if (past_capture(r, ph))
        return;
    double p0[3], p[3];
    unit_position(SR_FRAME_GLOBAL, ph0, r->e1, r->e2, p0);
    unit_position(SR_FRAME_GLOBAL, ph, r->e1, r->e2, p);
    double cr[3] = {p0[1] * p[2] - p0[2] * p[1], p0[2] * p[0] - p0[0] * p[2], p0[0] * p[1] - p0[1] * p[0]};
    double psi = r->swept + atan2(sqrt(dot3(cr, cr)), dot3(p0, p)); /* r->swept: still the step's start */
    out->crossing[out->n_crossings++] = (sr_crossing){psi, ph[SR_R]};
}

/* One step with control (step_control.h), then what a step may break: a
 * stepper failure, a non-finite state, a pole passage the global frame
 * cannot resolve. A step that crossed the sky sphere outward is redone to
 * land on r = R (*landed). *h: the step's length. Returns 1 if the ray
 * ended. */
static int take_step(ray *r, double *h, int *landed)
{
    double yprev[SR_DIM], ph_new[SR_DIM];
    memcpy(yprev, r->y, sizeof yprev);
    const turn_check tc = {r, r->ph[SR_PR] > 0};
    sr_step_status st =
        sr_control_step(&r->control, &r->stepper, yprev, r->ph[SR_R], r->y, h, turn_forbidden, &tc);
    if (st != SR_STEP_OK)
        return end_ray(r, SR_RAY_FAILED, reason_of_step(st));
    phase_of(&r->stepper, r->y, ph_new);
    if (!state_finite(ph_new))
        return end_ray(r, SR_RAY_FAILED, SR_REASON_NON_FINITE);
    if (r->stepper.sys.frame == SR_FRAME_GLOBAL && fabs(ph_new[SR_PH] - r->ph[SR_PH]) > POLE_MAX_DPHI &&
        fmin(fabs(sin(r->ph[SR_TH])), fabs(sin(ph_new[SR_TH]))) < POLE_NEAR)
        return end_ray(r, SR_RAY_FAILED, SR_REASON_POLE);
    *landed = 0;
    if (ph_new[SR_PR] < 0 && ph_new[SR_R] >= r->R) {
        st = land(&r->stepper, yprev, r->ph, *h, ph_new, r->R, r->y);
        if (st != SR_STEP_OK)
            return end_ray(r, SR_RAY_FAILED, reason_of_step(st));
        phase_of(&r->stepper, r->y, ph_new);
        *landed = 1;
    }
    if (r->crossings)
        find_crossings(r, yprev, r->ph, *h, ph_new);
    memcpy(r->ph, ph_new, sizeof ph_new);
    return 0;
}

/* After a step of length h that began at radius r_start: the counters, the
 * swept angle (planar: the in-plane angle itself; global: the angles between
 * successive positions), H, the orbit plane's tilt and the nearest pole
 * (global), the H and L errors near the photon sphere, r_min; then record. */
static void observe(ray *r, double r_start, double h)
{
    const double rg = r->stepper.sys.rg, *ph = r->ph;
    const sr_frame frame = r->stepper.sys.frame;
    double *pos = r->pos;
    r->steps++;
    r->s += h;
    if (frame == SR_FRAME_PLANAR) {
        if (r->track_pos) /* planar rays need positions only at the end, or to record */
            unit_position(frame, ph, r->e1, r->e2, pos);
        r->swept = ph[SR_PH];
    } else {
        double prev[3];
        memcpy(prev, pos, sizeof prev);
        unit_position(frame, ph, r->e1, r->e2, pos);
        double cr[3] = {prev[1] * pos[2] - prev[2] * pos[1], prev[2] * pos[0] - prev[0] * pos[2],
                        prev[0] * pos[1] - prev[1] * pos[0]};
        r->swept += atan2(sqrt(dot3(cr, cr)), dot3(prev, pos));
    }
    r->H = sr_hamiltonian(&r->stepper.sys, ph);
    if (fabs(r->H) > r->h_max)
        r->h_max = fabs(r->H);
    if (frame == SR_FRAME_GLOBAL) {
        const double *n0 = r->normal0;
        double tg[3], nn[3];
        unit_tangent(frame, ph, r->e1, r->e2, tg);
        nn[0] = pos[1] * tg[2] - pos[2] * tg[1];
        nn[1] = pos[2] * tg[0] - pos[0] * tg[2];
        nn[2] = pos[0] * tg[1] - pos[1] * tg[0];
        double cr[3] = {nn[1] * n0[2] - nn[2] * n0[1], nn[2] * n0[0] - nn[0] * n0[2],
                        nn[0] * n0[1] - nn[1] * n0[0]};
        r->tilt = fmax(r->tilt, atan2(sqrt(dot3(cr, cr)), dot3(nn, n0)));
        r->sin_min = fmin(r->sin_min, fabs(sin(ph[SR_TH])));
    }
    if (ph[SR_R] < DECISION_R * rg || r_start < DECISION_R * rg) { /* this step ended or began there */
        double ld = r->L0 > 0 ? fabs(angular_momentum(frame, ph) - r->L0) / r->L0 : 0;
        r->h_near = fmax(r->h_near, fabs(r->H));
        r->l_drift = fmax(r->l_drift, ld);
    }
    if (ph[SR_R] < r->out->r_min)
        r->out->r_min = ph[SR_R];
    record(r);
}

/* Landed on r = R: the sky point is where the ray is. */
static void land_on_sky(ray *r)
{
    unit_position(r->stepper.sys.frame, r->ph, r->e1, r->e2, r->pos);
    r->out->swept = r->swept;
    for (int i = 0; i < 3; i++)
        r->out->sky[i] = r->pos[i];
    end_ray(r, SR_RAY_ESCAPED, SR_REASON_SKY);
}

/* The ray's error estimate: its sky point against the closed form's for the
 * same b, direction and orbit plane (docs/physics.md, "The error estimate");
 * past SR_INACCURATE_RAD the reason says so. */
static void estimate_error(ray *r)
{
    sr_ray_result *out = r->out;
    out->error_estimate = NAN;
    if (out->status != SR_RAY_ESCAPED && out->status != SR_RAY_CAPTURED)
        return;
    double swept;
    sr_ray_status want = sr_exact_swept(r->stepper.sys.rg, r->r0, r->R, out->b, r->n_r >= 0, &swept);
    if (want == SR_RAY_UNDECIDED)
        return;
    if (want != out->status) {
        out->error_estimate = PI;
    } else if (want == SR_RAY_CAPTURED) {
        out->error_estimate = 0;
    } else {
        sr_ray_result ex;
        finish_sky(&ex, swept, r->e1, r->e2);
        const double *x = ex.sky, *y = out->sky;
        double cr[3] = {x[1] * y[2] - x[2] * y[1], x[2] * y[0] - x[0] * y[2], x[0] * y[1] - x[1] * y[0]};
        out->error_estimate = atan2(sqrt(dot3(cr, cr)), dot3(x, y));
    }
    if (out->error_estimate > SR_INACCURATE_RAD)
        out->reason = SR_REASON_INACCURATE;
}

/* The fate, as good as the conserved quantities that decide it: near b_c an
 * error dH or dL/L moves the effective delta by about as much, so a ray
 * within knife_width of the knife edge is undecided. H = 0 exactly and its
 * terms are O(1) with pt = 1: an |H| above H_BREAKDOWN is not a large error
 * but a broken ray (rk4 at tau ~ 5 reached 1e145 and still "escaped"),
 * whatever its fate looked like; so is an escape near a pole whose orbit
 * plane tilted. Then the result is filled. */
static void classify(ray *r)
{
    sr_ray_result *out = r->out;
    sr_ray_status status = r->status;
    sr_ray_reason reason = r->reason;
    if ((status == SR_RAY_ESCAPED || status == SR_RAY_CAPTURED) && r->stepper.sys.rg > 0 &&
        fabs(out->delta) < knife_width(r->h_near, r->l_drift)) {
        status = SR_RAY_UNDECIDED;
        reason = SR_REASON_KNIFE_EDGE;
    }
    if (status == SR_RAY_ESCAPED && !(r->h_max <= H_BREAKDOWN)) {
        status = SR_RAY_FAILED;
        reason = SR_REASON_STEP_TOO_LARGE;
    }
    if (status == SR_RAY_ESCAPED && r->sin_min < POLE_NEAR && r->tilt > POLE_MAX_TILT) {
        status = SR_RAY_FAILED;
        reason = SR_REASON_POLE;
    }
    if (status != SR_RAY_ESCAPED) {
        out->sky[0] = out->sky[1] = out->sky[2] = NAN;
        out->swept = status == SR_RAY_CAPTURED || status == SR_RAY_UNDECIDED ? r->swept : NAN;
    }
    out->status = status;
    out->reason = reason;
    out->steps = r->steps;
    out->evaluations = r->stepper.counts.evaluations;
    out->iterations = r->stepper.counts.iterations;
    out->rejected = r->stepper.counts.rejected;
    out->h_max = r->h_max;
    out->h_final = r->H;
    estimate_error(r);
}

sr_status sr_trace_ray(const sr_integration *in, const sr_ray_setup *setup, sr_ray_result *out,
                       sr_state_fn on_state, void *ctx, sr_error *err)
{
    ray r;
    sr_status st = start(&r, in, setup, out, err);
    if (st != SR_OK)
        return st;
    if (closed_form(&r) || initial_state(&r, on_state, ctx))
        return SR_OK;
    record(&r);
    for (;;) {
        if (setup->cancel && r.steps % SR_CANCEL_POLL_STEPS == 0 && *setup->cancel)
            return sr_fail(err, SR_ERR_CANCELLED, "", "the ray was cancelled after %ld steps", r.steps);
        double r_start = r.ph[SR_R], h;
        int landed;
        if (fate_before_step(&r) || take_step(&r, &h, &landed))
            break;
        observe(&r, r_start, h);
        if (landed) {
            land_on_sky(&r);
            break;
        }
    }
    classify(&r);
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

const char *sr_ray_reason_phrase(sr_ray_reason r)
{
    switch (r) {
    case SR_REASON_NONE: return "no reason recorded";
    case SR_REASON_SKY: return "it reached the sky sphere";
    case SR_REASON_TAIL: return "it was heading out far from the hole, and the rest of its bending was added in closed form";
    case SR_REASON_PHOTON_SPHERE: return "it came inside the photon sphere (1.5 rg) heading in, so it falls into the hole";
    case SR_REASON_HORIZON: return "it reached the horizon before the capture rule decided (a failure)";
    case SR_REASON_POLE: return "it passed too close to a pole of the spherical chart";
    case SR_REASON_STEP_TOO_LARGE: return "a step was too large for the method";
    case SR_REASON_NON_FINITE: return "the numbers stopped being finite";
    case SR_REASON_NO_CONVERGENCE: return "the implicit method's iteration did not converge";
    case SR_REASON_STEP_UNDERFLOW: return "the adaptive step became too small";
    case SR_REASON_KNIFE_EDGE: return "it skims the shadow's edge closer than the method can tell apart";
    case SR_REASON_STEP_LIMIT: return "it used up its step budget";
    case SR_REASON_INACCURATE: return "its fate is known, but its estimated error is over the accuracy bar";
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
    case SR_REASON_INACCURATE: return "inaccurate";
    }
    return "unknown";
}
