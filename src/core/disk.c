/* disk.c — the thin disk's physics: where its light comes from and how it
 * arrives. The Page-Thorne flux of a Schwarzschild disk and the emitter-
 * frame temperature it implies, the redshift g = nu_obs / nu_emit of a disk
 * point seen by a static eye, the checker pattern, and the colour of a disk
 * sample (a blackbody at g T, brightness included: I_nu / nu^3 is
 * invariant, so no magnification factor), from the two shading tables a
 * render builds once (disk.h). Pure functions of their arguments and of
 * those tables; the one constant (where the flux peaks) is computed once.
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

/* g of a disk point at r for an eye whose sqrt(1 - rg / r_obs) is lapse. */
static double redshift_seen(double M, double lapse, double r, double lz)
{
    const double omega = sqrt(M / (r * r * r));
    return sqrt(1.0 - 3.0 * M / r) / (lapse * (1.0 - omega * lz));
}

double sr_disk_redshift(double rg, double r, double r_obs, double lz)
{
    return redshift_seen(0.5 * rg, sqrt(1.0 - rg / r_obs), r, lz);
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

/* s = sqrt(M / r) at the ISCO, r = 6M. */
#define S_ISCO 0.40824829046386301637

/* What multiplies the flux table's entry back to F(r) / F_max: s^6 (the fall
 * far out) times (1 - s / s_isco)^2 (the double zero at the ISCO), so that
 * the entry is smooth and positive and its interpolation keeps F's relative
 * accuracy up to the inner edge (where a faint ring still shows: T is F^(1/4)). */
static double flux_factor(double s)
{
    const double s2 = s * s, z = 1.0 - s / S_ISCO;
    return s2 * s2 * s2 * z * z;
}

/* ln (g T(r)) of a disk point (its shift g), or -inf where it gives no light. */
static double ln_shifted_temperature(const disk_shading *ds, double rg, double r, double g)
{
    if (!(g > 0))
        return -INFINITY;
    if (!ds->page_thorne)
        return log(g) + ds->ln_t0;
    const double s = sqrt(0.5 * rg / r), q = (s - ds->s_lo) * ds->inv_ds;
    int i = q > 0 ? (int)q : 0;
    if (i > SR_DISK_FLUX_ENTRIES - 2)
        i = SR_DISK_FLUX_ENTRIES - 2;
    const double f = q - i;
    /* T / disk.temperature = (F / F_max)^(1/4); g T from one log of g^4 F */
    const double g2 = g * g,
                 x = (ds->flux[i] + f * (ds->flux[i + 1] - ds->flux[i])) * flux_factor(s) * (g2 * g2);
    return x > 0 ? ds->ln_t0 + 0.25 * log(x) : -INFINITY;
}

void sr_disk_light(const disk_shading *ds, double rg, double r, double g, double rgb[3])
{
    const double ln_gt = ln_shifted_temperature(ds, rg, r, g);
    if (ln_gt == -INFINITY) {
        rgb[0] = rgb[1] = rgb[2] = 0;
        return;
    }
    sr_colour_blackbody_ln(ds->colours, ln_gt, ds->scale, rgb);
}

/* A display cell is followed by its line to within this (of white) at its middle. */
#define DISPLAY_TOLERANCE (0.05f / 255.0f)

void sr_disk_display(const disk_shading *ds, double rg, double r, double g, float rgb[3])
{
    const double ln_gt = ln_shifted_temperature(ds, rg, r, g);
    if (ln_gt == -INFINITY) {
        rgb[0] = rgb[1] = rgb[2] = 0;
        return;
    }
    const double q = (ln_gt - ds->ln_lo) * ds->inv_dln;
    int i = q > 0 ? (int)q : 0; /* colder than the colour table: its coldest entry, as sr_colour_blackbody */
    double f = q > 0 ? q - i : 0;
    if (i > SR_DISK_DISPLAY_ENTRIES - 2) {
        i = SR_DISK_DISPLAY_ENTRIES - 2;
        f = 1;
    }
    if (ds->display_exact[i]) { /* a cell the line between its ends does not follow */
        sr_colour_toned(ds->colours, ln_gt, ds->scale, rgb);
        return;
    }
    for (int k = 0; k < 3; k++)
        rgb[k] = ds->display[i][k] + (float)f * (ds->display[i + 1][k] - ds->display[i][k]);
}

void sr_disk_shading_init(const sr_scene *s, disk_shading *ds)
{
    const sr_colour_table *t = sr_colour_table_get();
    sr_disk_eye_init(s, &ds->eye);
    ds->colours = t;
    /* exposure 0: a blackbody at disk.temperature seen unshifted has Y = 1 */
    ds->scale = exp2(s->camera.exposure) / sr_colour_luminance(t, s->disk.temperature);
    ds->ln_t0 = log(s->disk.temperature);
    ds->page_thorne = s->disk.emission == SR_EMISSION_PAGE_THORNE;
    /* the tables are the disk's light: a checker, a redshift or an order map shows none */
    if (s->output != SR_OUTPUT_IMAGE || s->disk.emission == SR_EMISSION_CHECKER)
        return;
    const double M = 0.5 * s->rg;
    ds->s_lo = sqrt(M / s->disk.outer);
    ds->inv_ds = (SR_DISK_FLUX_ENTRIES - 1) / (sqrt(M / s->disk.inner) - ds->s_lo);
    if (ds->page_thorne) {
        const int n = SR_DISK_FLUX_ENTRIES;
        for (int i = 0; i < n; i++) {
            const double si = ds->s_lo + i / ds->inv_ds;
            ds->flux[i] = sr_page_thorne_flux(1.0 / (si * si)) / flux_factor(si);
        }
        /* an inner edge at the ISCO is 0 / 0 there: the entries' quadratic, carried on */
        if (1.0 - ds->s_lo / S_ISCO - (n - 1) / (ds->inv_ds * S_ISCO) < 1e-6)
            ds->flux[n - 1] = 3.0 * ds->flux[n - 2] - 3.0 * ds->flux[n - 3] + ds->flux[n - 4];
    }
    /* the display table spans the colour table's temperatures */
    ds->ln_lo = t->log_t0;
    ds->inv_dln = (SR_DISK_DISPLAY_ENTRIES - 1) * t->inv_dlog / (SR_COLOUR_ENTRIES - 1);
    for (int i = 0; i < SR_DISK_DISPLAY_ENTRIES; i++)
        sr_colour_toned(t, ds->ln_lo + i / ds->inv_dln, ds->scale, ds->display[i]);
    /* Where the toned colour bends within a cell more than the line between
     * its ends can follow (a channel of a saturated colour crossing zero, the
     * steep Wien side of a cold disk at a high exposure), the cell's samples
     * take the long way: checked at each cell's middle. */
    for (int i = 0; i + 1 < SR_DISK_DISPLAY_ENTRIES; i++) {
        float mid[3];
        sr_colour_toned(t, ds->ln_lo + (i + 0.5) / ds->inv_dln, ds->scale, mid);
        ds->display_exact[i] = 0;
        for (int k = 0; k < 3; k++)
            if (fabsf(mid[k] - 0.5f * (ds->display[i][k] + ds->display[i + 1][k])) > DISPLAY_TOLERANCE)
                ds->display_exact[i] = 1;
    }
    ds->display_exact[SR_DISK_DISPLAY_ENTRIES - 1] = 0;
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

void sr_disk_eye_init(const sr_scene *s, disk_eye *eye)
{
    eye->M = 0.5 * s->rg;
    eye->inner = s->disk.inner;
    eye->outer = s->disk.outer;
    eye->lapse = sqrt(1.0 - s->rg / s->observer.r);
    eye->lz_scale = -s->observer.r / sqrt(1.0 - s->rg / s->observer.r);
}

void sr_disk_report_ray(const sr_scene *s, const double e1[3], const double d[3], const sr_ray_result *res,
                        double doppler, sr_disk_report *out)
{
    disk_eye eye;
    sr_disk_eye_init(s, &eye);
    sr_disk_report_from(&eye, e1, d, res, doppler, out);
}

void sr_disk_report_from(const disk_eye *eye, const double e1[3], const double d[3], const sr_ray_result *res,
                         double doppler, sr_disk_report *out)
{
    out->n = res->n_crossings;
    out->hit = -1;
    if (out->n == 0)
        return;
    /* L_z / E of the photon travelling from the disk to the eye: minus the
     * traced ray's, b (e1 x e2)_z = (r0 / sqrt(1 - rg / r0)) (e1 x d)_z */
    const double lz = eye->lz_scale * (e1[0] * d[1] - e1[1] * d[0]);
    for (int k = 0; k < out->n; k++) {
        sr_disk_crossing *c = &out->crossing[k];
        c->psi = res->crossing[k].psi;
        c->r = res->crossing[k].r;
        double half_turns = floor(c->psi / PI);
        c->order = half_turns > 0 ? (half_turns < 1e6 ? (int)half_turns : 1000000) : 0;
        c->inside = c->r >= eye->inner && c->r <= eye->outer;
        c->g = c->inside ? doppler * redshift_seen(eye->M, eye->lapse, c->r, lz) : NAN;
        if (c->inside && out->hit < 0)
            out->hit = k;
    }
}
