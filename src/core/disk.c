/* disk.c — the thin disk's physics: where its light comes from and how it
 * arrives. The Page-Thorne flux of a Schwarzschild disk and the emitter-
 * frame temperature it implies, the redshift g = nu_obs / nu_emit of a disk
 * point seen by a static eye, the checker pattern, and the colour of a disk
 * sample (a blackbody at g T, brightness included: I_nu / nu^3 is
 * invariant, so no magnification factor). Pure functions of their
 * arguments; the one constant (where the flux peaks) is computed once.
 * docs/physics.md, "The thin disk".
 */
#include <math.h>
#include <pthread.h>

#include "colour.h"
#include "disk.h"

static const double PI = 3.14159265358979323846;

/* The Page-Thorne flux of a Schwarzschild disk up to a constant, r in units
 * of M (x = sqrt r; Page & Thorne 1974, their F(r) for a = 0 in closed
 * form): zero at the ISCO r = 6, largest near r = 9.55. */
static double page_thorne_shape(double r)
{
    if (!(r > 6.0))
        return 0.0;
    const double s3 = sqrt(3.0), s6 = sqrt(6.0), x = sqrt(r);
    double ln = log(((x + s3) * (s6 - s3)) / ((x - s3) * (s6 + s3)));
    return (x - s6 + 0.5 * s3 * ln) / ((r - 3.0) * r * r * x);
}

static double PEAK; /* page_thorne_shape at its maximum */
static pthread_once_t PEAK_ONCE = PTHREAD_ONCE_INIT;

/* Golden-section search for the maximum on [6, 30] (it lies near 9.55). */
static void find_peak(void)
{
    const double phi = 0.5 * (sqrt(5.0) - 1.0);
    double a = 6.0, b = 30.0, c = b - phi * (b - a), d = a + phi * (b - a);
    for (int it = 0; it < 200 && b - a > 1e-13; it++) {
        if (page_thorne_shape(c) > page_thorne_shape(d))
            b = d;
        else
            a = c;
        c = b - phi * (b - a);
        d = a + phi * (b - a);
    }
    PEAK = page_thorne_shape(0.5 * (a + b));
}

double sr_page_thorne_flux(double r_over_m)
{
    pthread_once(&PEAK_ONCE, find_peak);
    return page_thorne_shape(r_over_m) / PEAK;
}

double sr_disk_emitter_temperature(const sr_scene *s, double r)
{
    if (s->disk.emission == SR_EMISSION_UNIFORM)
        return s->disk.temperature;
    const double M = 0.5 * s->rg;
    return s->disk.temperature * sqrt(sqrt(sr_page_thorne_flux(r / M)));
}

double sr_disk_redshift(double rg, double r, double r_obs, double lz)
{
    const double M = 0.5 * rg, omega = sqrt(M / (r * r * r));
    return sqrt(1.0 - 3.0 * M / r) / (sqrt(1.0 - rg / r_obs) * (1.0 - omega * lz));
}

/* The checker's two paints (display sRGB, not light: never shifted). */
static const float CHECKER[2][3] = {{0.95f, 0.55f, 0.15f}, {0.92f, 0.92f, 0.85f}};

void sr_disk_checker(double rg, double r, double phi, float rgb[3])
{
    long a = (long)floor(r / rg), b = (long)floor(phi / (PI / 12.0)); /* 1 rg, 15 degrees */
    const float *c = CHECKER[(a + b) & 1];
    rgb[0] = c[0];
    rgb[1] = c[1];
    rgb[2] = c[2];
}

void sr_disk_light(const sr_scene *s, const disk_shading *ds, double r, double g, double rgb[3])
{
    const double T = sr_disk_emitter_temperature(s, r);
    if (!(T > 0) || !(g > 0)) {
        rgb[0] = rgb[1] = rgb[2] = 0;
        return;
    }
    sr_colour_blackbody(ds->colours, g * T, ds->scale, rgb);
}

void sr_disk_shading_init(const sr_scene *s, disk_shading *ds)
{
    ds->colours = sr_colour_table_get();
    /* exposure 0: a blackbody at disk.temperature seen unshifted has Y = 1 */
    ds->scale = exp2(s->camera.exposure) / sr_colour_luminance(ds->colours, s->disk.temperature);
}

/* The ray's plane: e1 and e2, the unit part of d across e1 (the tracer's construction). */
static void plane_of(const double e1[3], const double d[3], double e2[3])
{
    double nr = d[0] * e1[0] + d[1] * e1[1] + d[2] * e1[2];
    for (int k = 0; k < 3; k++)
        e2[k] = d[k] - nr * e1[k];
    double np = sqrt(e2[0] * e2[0] + e2[1] * e2[1] + e2[2] * e2[2]);
    if (np > 0)
        for (int k = 0; k < 3; k++)
            e2[k] /= np;
}

double sr_disk_crossing_phi(const double e1[3], const double d[3], double psi)
{
    double e2[3];
    plane_of(e1, d, e2);
    const double cs = cos(psi), sn = sin(psi);
    double phi = atan2(cs * e1[1] + sn * e2[1], cs * e1[0] + sn * e2[0]);
    return phi < 0 ? phi + 2 * PI : phi;
}

void sr_disk_report_ray(const sr_scene *s, const double e1[3], const double d[3], const sr_ray_result *res,
                        double doppler, sr_disk_report *out)
{
    out->n = res->n_crossings;
    out->hit = -1;
    if (out->n == 0)
        return;
    /* L_z / E of the photon travelling from the disk to the eye: minus the
     * traced ray's, b (e1 x e2)_z = (r0 / sqrt(1 - rg / r0)) (e1 x d)_z */
    const double r0 = s->observer.r, lz = -r0 / sqrt(1.0 - s->rg / r0) * (e1[0] * d[1] - e1[1] * d[0]);
    for (int k = 0; k < out->n; k++) {
        sr_disk_crossing *c = &out->crossing[k];
        c->psi = res->crossing[k].psi;
        c->r = res->crossing[k].r;
        double half_turns = floor(c->psi / PI);
        c->order = half_turns > 0 ? (half_turns < 1e6 ? (int)half_turns : 1000000) : 0;
        c->inside = c->r >= s->disk.inner && c->r <= s->disk.outer;
        c->g = c->inside ? doppler * sr_disk_redshift(s->rg, c->r, s->observer.r, lz) : NAN;
        if (c->inside && out->hit < 0)
            out->hit = k;
    }
}
