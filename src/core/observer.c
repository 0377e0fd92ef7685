/* observer.c — the moving eye: the velocity each observer.motion gives
 * (measured by the static observer at the eye, in the hole's axes), the
 * aberration of light and the Doppler factor between the eye's frame and the
 * static one, the shift of light from a static source, and the eye's own
 * local frame (its 4-velocity and a boosted tetrad, from the metric) that
 * mode direct starts its rays from.
 *
 * Two routes on purpose: mode table maps a pixel's direction with the
 * special-relativistic aberration formula (sr_aberrate, three-vectors only);
 * mode direct projects the photon's 4-momentum, built from the eye's
 * 4-velocity and tetrad, onto the static observer (sr_observer_frame_*),
 * so the two modes check each other. docs/physics.md, "The moving eye".
 * Owns no state; never allocates.
 */
#include <math.h>
#include <string.h>

#include "symray.h"

static const double DEG = 3.14159265358979323846 / 180.0;

static double dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

const char *sr_motion_name(sr_motion m)
{
    static const char *const names[] = {"static", "orbit", "infall", "velocity"};
    return m >= SR_MOTION_STATIC && m <= SR_MOTION_VELOCITY ? names[m] : "static";
}

/* The static observer's unit vectors at the eye: r-hat, theta-hat, phi-hat
 * in the hole's axes (well defined on the axis too: phi is observer.phi). */
static void spherical_units(const sr_scene *s, double er[3], double eth[3], double eph[3])
{
    const double th = s->observer.theta * DEG, ph = s->observer.phi * DEG;
    const double st = sin(th), ct = cos(th), sp = sin(ph), cp = cos(ph);
    er[0] = st * cp, er[1] = st * sp, er[2] = ct;
    eth[0] = ct * cp, eth[1] = ct * sp, eth[2] = -st;
    eph[0] = -sp, eph[1] = cp, eph[2] = 0;
}

void sr_observer_velocity(const sr_scene *s, double v[3])
{
    double er[3], eth[3], eph[3];
    spherical_units(s, er, eth, eph);
    const double r = s->observer.r, rg = s->rg;
    v[0] = v[1] = v[2] = 0;
    switch (s->observer.motion) {
    case SR_MOTION_ORBIT: { /* a circular geodesic along z x r-hat = sin(theta) phi-hat: v = sqrt(M / (r - 2M)) */
        const double speed = sqrt(0.5 * rg / (r - rg));
        for (int k = 0; k < 3; k++)
            v[k] = speed * eph[k];
        break;
    }
    case SR_MOTION_INFALL: { /* from rest at infinity: v = sqrt(rg / r) inward */
        const double speed = sqrt(rg / r);
        for (int k = 0; k < 3; k++)
            v[k] = -speed * er[k];
        break;
    }
    case SR_MOTION_VELOCITY:
        memcpy(v, s->observer.velocity, 3 * sizeof *v);
        break;
    default:
        break;
    }
}

double sr_aberrate(const double v[3], const double d_moving[3], double d_static[3])
{
    const double v2 = dot3(v, v);
    if (!(v2 > 0)) {
        memcpy(d_static, d_moving, 3 * sizeof *d_static);
        return 1.0;
    }
    const double gamma = 1.0 / sqrt(1.0 - v2), vd = dot3(v, d_moving), inv = 1.0 / (1.0 - vd);
    /* d = [(d'par - v) + d'perp / gamma] / (1 - v.d'); d'par = (v.d' / v^2) v */
    const double par = vd / v2;
    for (int k = 0; k < 3; k++) {
        const double dpar = par * v[k];
        d_static[k] = ((dpar - v[k]) + (d_moving[k] - dpar) / gamma) * inv;
    }
    return inv / gamma;
}

double sr_doppler_static(const double v[3], const double d_static[3])
{
    const double v2 = dot3(v, v);
    return v2 > 0 ? (1.0 + dot3(v, d_static)) / sqrt(1.0 - v2) : 1.0;
}

double sr_sky_shift(double rg, double r_obs, double sky_radius, double doppler)
{
    const double at_sky = isinf(sky_radius) ? 1.0 : sqrt(1.0 - rg / sky_radius);
    return doppler * at_sky / sqrt(1.0 - rg / r_obs);
}

/* ------------------------------------------------------ the eye's frame
 * Components on (t, r, theta-hat, phi-hat): the coordinate t and r, and the
 * static observer's unit legs across r (the angular part of the metric is
 * r^2 dOmega^2, so these are orthonormal and need no pole). The metric there
 * is diag(-f, 1/f, 1, 1), f = 1 - rg / r. */

static double metric_dot(double f, const double a[4], const double b[4])
{
    return -f * a[0] * b[0] + a[1] * b[1] / f + a[2] * b[2] + a[3] * b[3];
}

void sr_observer_frame_from_scene(const sr_scene *s, sr_observer_frame *fr)
{
    memset(fr, 0, sizeof *fr);
    const double rg = s->rg, r = s->observer.r, f = 1.0 - rg / r, M = 0.5 * rg;
    fr->f = f;
    spherical_units(s, fr->er, fr->eth, fr->eph);
    /* the static observer n and its legs along r, theta, phi */
    const double n[4] = {1.0 / sqrt(f), 0, 0, 0};
    const double leg_r[4] = {0, sqrt(f), 0, 0}, leg_th[4] = {0, 0, 1, 0}, leg_ph[4] = {0, 0, 0, 1};
    memcpy(fr->n, n, sizeof fr->n);
    double *u = fr->u;
    switch (s->observer.motion) {
    case SR_MOTION_ORBIT: /* the circular geodesic: u^t = 1/sqrt(1 - 3M/r), r dphi/dtau = sqrt(M/r) u^t */
        u[0] = 1.0 / sqrt(1.0 - 3.0 * M / r);
        u[3] = sqrt(M / r) * u[0];
        break;
    case SR_MOTION_INFALL: /* E = -u_t = 1 (at rest at infinity): u^t = 1/f, (u^r)^2 = E^2 - f = rg/r */
        u[0] = 1.0 / f;
        u[1] = -sqrt(rg / r);
        break;
    default: { /* static, or the given velocity: u = gamma (n + v^i e_i) */
        double v[3];
        sr_observer_velocity(s, v);
        const double gamma = 1.0 / sqrt(1.0 - dot3(v, v));
        const double vr = dot3(v, fr->er), vth = dot3(v, fr->eth), vph = dot3(v, fr->eph);
        for (int k = 0; k < 4; k++)
            u[k] = gamma * (n[k] + vr * leg_r[k] + vth * leg_th[k] + vph * leg_ph[k]);
        break;
    }
    }
    /* The eye's legs along the hole's axes: the static legs carried by the
     * boost from n to u in their plane (no rotation),
     * L X = X + [g(u + n, X) / (1 - g(u, n))] (u + n) - 2 g(n, X) u,
     * whose last term vanishes on legs across n. */
    const double un = metric_dot(f, u, n);
    double upn[4];
    for (int k = 0; k < 4; k++)
        upn[k] = u[k] + n[k];
    for (int j = 0; j < 3; j++) {
        double axis[3] = {0, 0, 0}, X[4];
        axis[j] = 1;
        const double a = dot3(axis, fr->er), b = dot3(axis, fr->eth), c = dot3(axis, fr->eph);
        for (int k = 0; k < 4; k++)
            X[k] = a * leg_r[k] + b * leg_th[k] + c * leg_ph[k];
        const double w = metric_dot(f, upn, X) / (1.0 - un);
        for (int k = 0; k < 4; k++)
            fr->leg[j][k] = X[k] + w * upn[k];
    }
}

double sr_observer_frame_direction(const sr_observer_frame *fr, const double d_cam[3], double d_static[3])
{
    const double f = fr->f;
    /* the light arriving along -d_cam, with unit energy in the eye's frame */
    double p[4];
    for (int k = 0; k < 4; k++)
        p[k] = fr->u[k] - d_cam[0] * fr->leg[0][k] - d_cam[1] * fr->leg[1][k] - d_cam[2] * fr->leg[2][k];
    /* what the static observer measures: its energy and the direction it comes from */
    const double energy = -metric_dot(f, p, fr->n);
    const double leg_r[4] = {0, sqrt(f), 0, 0}, leg_th[4] = {0, 0, 1, 0}, leg_ph[4] = {0, 0, 0, 1};
    const double pr = metric_dot(f, p, leg_r), pth = metric_dot(f, p, leg_th), pph = metric_dot(f, p, leg_ph);
    for (int k = 0; k < 3; k++)
        d_static[k] = -(pr * fr->er[k] + pth * fr->eth[k] + pph * fr->eph[k]) / energy;
    return 1.0 / energy;
}
