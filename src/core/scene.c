/* scene.c — the scene's defaults and the rules that tie its fields together
 * (rg < observer.r < sky.radius, the pixel budget, the sky image name, which
 * mode answers), and the zoom ladder's framing (a rung is a scene).
 * Per-field ranges live in the io layer's parameter table (src/io/params.c);
 * the core cannot see it and does not repeat it, apart from the integrator's
 * own checks in sr_integration_validate. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "symray.h"

/* The largest image, width * height (4096 x 4096): bounds one render's memory. */
#define SR_MAX_PIXELS 16777216L

void sr_scene_defaults(sr_scene *s)
{
    memset(s, 0, sizeof *s);
    s->rg = 1.0;
    s->observer.r = 20.0;
    s->observer.theta = 90.0;
    s->observer.phi = 0.0;
    s->camera.forward_set = 0; /* toward the hole */
    s->camera.up[2] = 1.0;
    s->camera.fov = 60.0;
    s->camera.width = 640;
    s->camera.height = 360;
    s->camera.samples = 1;
    s->camera.exposure = 0.0;
    s->sky.kind = SR_SKY_STARS;
    s->sky.radius = INFINITY;
    s->sky.image[0] = '\0';
    s->sky.temperature = SR_SKY_T_DEFAULT;
    s->observer.motion = SR_MOTION_STATIC;
    s->observer.velocity_set = 0;
    s->disk.kind = SR_DISK_NONE;
    s->disk.emission = SR_EMISSION_PAGE_THORNE;
    s->disk.temperature = 9000.0;
    s->disk.opacity = SR_OPACITY_OPAQUE;
    sr_integration_defaults(&s->integrator);
    s->tau_given = 0;
    sr_scene_sync_follows(s);
    s->mode = SR_MODE_TABLE;
    s->output = SR_OUTPUT_IMAGE;
    /* a tenth of the accuracy bar (1e-8 rad), leaving the rest to the integrator */
    s->table_tolerance = 1e-9;
    s->animation.path = SR_FILM_ORBIT;
    s->animation.frames = 120;
    s->animation.fps = 30;
    s->animation.to_r = sr_default_film_to_r(s->rg);
    s->animation.from_rung = SR_FILM_MIN_RUNG;
    s->animation.rungs = 2;
    s->animation.quality = 80;
    s->animation.lossless = 0;
}

double sr_default_film_to_r(double rg) { return SR_FILM_TO_R_RG * (rg > 0 ? rg : 1.0); }

/* In units of rg (of 1 without a hole, as the default step: a disk needs a
 * hole, but the field keeps a valid value). */
double sr_default_disk_inner(double rg) { return SR_DISK_INNER_RG * (rg > 0 ? rg : 1.0); }
double sr_default_disk_outer(double rg) { return SR_DISK_OUTER_RG * (rg > 0 ? rg : 1.0); }

void sr_scene_sync_follows(sr_scene *s)
{
    if (!s->tau_given)
        s->integrator.tau = sr_method_default_tau(s->integrator.method, s->rg);
    if (!s->disk.inner_given)
        s->disk.inner = sr_default_disk_inner(s->rg);
    if (!s->disk.outer_given)
        s->disk.outer = sr_default_disk_outer(s->rg);
    if (!s->animation.to_r_given)
        s->animation.to_r = sr_default_film_to_r(s->rg);
}

int sr_output_is_diagnostic(sr_output o) { return o >= SR_OUTPUT_STEPS && o <= SR_OUTPUT_STATUS; }

/* The disk's rules: an annulus outside the photon sphere (circular orbits
 * exist there), Page-Thorne from the ISCO, a hole to orbit, an eye not
 * inside the disk, a disk inside the sky. */
static sr_status validate_disk(const sr_scene *s, sr_error *err)
{
    char rule[224];
    if (s->disk.kind == SR_DISK_NONE)
        return SR_OK;
    if (!(s->rg > 0))
        return sr_fail_rule(err, SR_ERR_RULE, "disk.kind", "a disk orbits a hole: disk.kind thin needs rg > 0",
                            "rg = %.15g", s->rg);
    if (!(s->disk.inner < s->disk.outer)) {
        snprintf(rule, sizeof rule, "disk.inner must be less than disk.outer = %.15g", s->disk.outer);
        return sr_fail_rule(err, SR_ERR_RULE, "disk.inner", rule, "%.15g", s->disk.inner);
    }
    snprintf(rule, sizeof rule, "disk.inner must be greater than 1.5 rg = %.15g, outside the photon sphere (no "
                                "circular orbit inside it)", SR_PHOTON_SPHERE * s->rg);
    if (!(s->disk.inner > SR_PHOTON_SPHERE * s->rg))
        return sr_fail_rule(err, SR_ERR_RULE, "disk.inner", rule, "%.15g", s->disk.inner);
    snprintf(rule, sizeof rule, "disk.emission page-thorne starts at the ISCO: disk.inner must be at least "
                                "3 rg = %.15g", SR_DISK_INNER_RG * s->rg);
    if (s->disk.emission == SR_EMISSION_PAGE_THORNE && !(s->disk.inner >= SR_DISK_INNER_RG * s->rg * (1 - 1e-12)))
        return sr_fail_rule(err, SR_ERR_RULE, "disk.inner", rule, "%.15g", s->disk.inner);
    if (!(s->disk.outer < s->sky.radius)) {
        snprintf(rule, sizeof rule, "disk.outer must be less than sky.radius = %.15g", s->sky.radius);
        return sr_fail_rule(err, SR_ERR_RULE, "disk.outer", rule, "%.15g", s->disk.outer);
    }
    if (s->observer.theta == 90.0 && s->observer.r >= s->disk.inner && s->observer.r <= s->disk.outer) {
        snprintf(rule, sizeof rule, "an eye in the disk's plane must be outside the annulus: observer.r must be "
                                    "less than disk.inner = %.15g or greater than disk.outer = %.15g",
                 s->disk.inner, s->disk.outer);
        return sr_fail_rule(err, SR_ERR_RULE, "observer.r", rule, "%.15g", s->observer.r);
    }
    return SR_OK;
}

/* The moving eye's rules: an orbit needs a circular light-slower orbit
 * (outside the photon sphere) and a direction to move in (not on the
 * axis); a velocity is given exactly when motion is velocity, and is
 * slower than light. */
static sr_status validate_motion(const sr_scene *s, sr_error *err)
{
    const sr_motion m = s->observer.motion;
    if (!(m >= SR_MOTION_STATIC && m <= SR_MOTION_VELOCITY))
        return sr_fail(err, SR_ERR_TYPE, "observer.motion", "observer.motion must be static, orbit, infall or velocity");
    if (m == SR_MOTION_ORBIT) {
        char rule[160];
        snprintf(rule, sizeof rule, "observer.motion orbit needs observer.r greater than 1.5 rg = %.15g, outside "
                                    "the photon sphere (no circular orbit at or inside it)", SR_PHOTON_SPHERE * s->rg);
        if (!(s->observer.r > SR_PHOTON_SPHERE * s->rg))
            return sr_fail_rule(err, SR_ERR_RULE, "observer.motion", rule, "observer.r = %.15g", s->observer.r);
        if (s->observer.theta == 0.0 || s->observer.theta == 180.0)
            return sr_fail_rule(err, SR_ERR_RULE, "observer.motion",
                                "observer.motion orbit moves along z x r-hat, which vanishes at a pole: "
                                "observer.theta must not be 0 or 180", "%.15g", s->observer.theta);
    }
    if (m == SR_MOTION_VELOCITY && !s->observer.velocity_set)
        return sr_fail_rule(err, SR_ERR_RULE, "observer.velocity",
                            "observer.motion velocity needs observer.velocity [vx, vy, vz]", "%s", "");
    if (m != SR_MOTION_VELOCITY && s->observer.velocity_set)
        return sr_fail_rule(err, SR_ERR_RULE, "observer.velocity",
                            "observer.velocity is only for observer.motion velocity", "observer.motion %s",
                            sr_motion_name(m));
    if (m == SR_MOTION_VELOCITY) {
        const double *v = s->observer.velocity;
        const double speed = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
        if (!(speed < 1.0))
            return sr_fail_rule(err, SR_ERR_RULE, "observer.velocity",
                                "observer.velocity must be slower than light: |v| < 1", "|v| = %.15g", speed);
    }
    return SR_OK;
}

/* Non-zero and finite: some component is non-zero and none is NaN or infinite.
 * (Judged per component, so a tiny vector whose squared norm underflows still
 * counts as a direction; the camera must normalise it with scaling.) */
static int is_direction(const double v[3])
{
    int nonzero = 0;
    for (int i = 0; i < 3; i++) {
        if (!isfinite(v[i]))
            return 0;
        if (v[i] != 0.0)
            nonzero = 1;
    }
    return nonzero;
}

static int is_alnum(char c)
{
    return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9');
}

/* ^[A-Za-z0-9][A-Za-z0-9_.-]{0,62}$ and no "..": a stored sky's name can never
 * climb out of the directory it is looked up in. */
static int is_sky_name(const char *name, size_t cap)
{
    const char *end = memchr(name, '\0', cap);
    size_t n = end ? (size_t)(end - name) : cap;
    if (n == 0 || n > 63 || n >= cap || !is_alnum(name[0]))
        return 0;
    for (size_t i = 1; i < n; i++)
        if (!is_alnum(name[i]) && name[i] != '_' && name[i] != '.' && name[i] != '-')
            return 0;
    return strstr(name, "..") == NULL;
}

int sr_sky_name_valid(const char *name) { return is_sky_name(name, strlen(name) + 1); }

/* A copy fit to quote in a message: printable ASCII, '?' for anything else. */
static void quotable(char *out, size_t cap, const char *in, size_t in_cap)
{
    size_t i = 0;
    for (; i + 1 < cap && i < in_cap && in[i]; i++)
        out[i] = (in[i] >= 0x20 && in[i] < 0x7f && in[i] != '"' && in[i] != '\\') ? in[i] : '?';
    out[i] = '\0';
}

sr_status sr_scene_validate(const sr_scene *s, sr_error *err)
{
    if (!(s->rg >= 0.0 && isfinite(s->rg)))
        return sr_fail_range(err, "rg", 0, INFINITY, 0, "and finite", "%.15g", s->rg);
    char rel[160];
    if (!(s->observer.r > s->rg)) {
        snprintf(rel, sizeof rel, "observer.r must be greater than rg = %.15g", s->rg);
        return sr_fail_rule(err, SR_ERR_RULE, "observer.r", rel, "%.15g", s->observer.r);
    }
    if (!isfinite(s->observer.r))
        return sr_fail_range(err, "observer.r", s->rg, INFINITY, 1, "", "%.15g", s->observer.r);
    if (!(s->sky.radius > s->observer.r)) {
        snprintf(rel, sizeof rel, "sky.radius must be greater than observer.r = %.15g, or infinite", s->observer.r);
        return sr_fail_rule(err, SR_ERR_RULE, "sky.radius", rel, "%.15g", s->sky.radius);
    }
    if (s->camera.forward_set && !is_direction(s->camera.forward))
        return sr_fail_rule(err, SR_ERR_RULE, "camera.forward",
                            "camera.forward must be a finite non-zero vector, or null to look at the hole", "%s", "");
    if (!is_direction(s->camera.up))
        return sr_fail_rule(err, SR_ERR_RULE, "camera.up", "camera.up must be a finite non-zero vector", "%s", "");
    if (s->camera.width < 1 || s->camera.height < 1)
        return sr_fail_range(err, s->camera.width < 1 ? "camera.width" : "camera.height", 1, INFINITY, 0, "pixels",
                             "%d", s->camera.width < 1 ? s->camera.width : s->camera.height);
    if (s->camera.samples < 1 || s->camera.samples > SR_MAX_SAMPLES) /* the render loop's bound */
        return sr_fail_range(err, "camera.samples", 1, SR_MAX_SAMPLES, 0, "", "%d", s->camera.samples);
    if (s->crop.width != 0 || s->crop.height != 0) {
        const int W = s->camera.width, H = s->camera.height;
        if (s->crop.width < 1 || s->crop.height < 1)
            return sr_fail_rule(err, SR_ERR_RULE, s->crop.width < 1 ? "crop.width" : "crop.height",
                                "crop.width and crop.height must both be at least 1, or both 0 for no crop",
                                "%d x %d", s->crop.width, s->crop.height);
        char rule[96];
        if (s->crop.x < 0 || s->crop.x > W - 1) {
            snprintf(rule, sizeof rule, "crop.x must be in [0, camera.width - 1 = %d]", W - 1);
            sr_fail_rule(err, SR_ERR_RANGE, "crop.x", rule, "%d", s->crop.x);
            sr_error_bounds(err, 0, W - 1, 0);
            return SR_EINVAL;
        }
        if (s->crop.y < 0 || s->crop.y > H - 1) {
            snprintf(rule, sizeof rule, "crop.y must be in [0, camera.height - 1 = %d]", H - 1);
            sr_fail_rule(err, SR_ERR_RANGE, "crop.y", rule, "%d", s->crop.y);
            sr_error_bounds(err, 0, H - 1, 0);
            return SR_EINVAL;
        }
        if (s->crop.width > W - s->crop.x) {
            snprintf(rule, sizeof rule, "crop.x + crop.width must be at most camera.width = %d", W);
            sr_fail_rule(err, SR_ERR_RANGE, "crop.width", rule, "%d + %d", s->crop.x, s->crop.width);
            sr_error_bounds(err, 1, W - s->crop.x, 0);
            return SR_EINVAL;
        }
        if (s->crop.height > H - s->crop.y) {
            snprintf(rule, sizeof rule, "crop.y + crop.height must be at most camera.height = %d", H);
            sr_fail_rule(err, SR_ERR_RANGE, "crop.height", rule, "%d + %d", s->crop.y, s->crop.height);
            sr_error_bounds(err, 1, H - s->crop.y, 0);
            return SR_EINVAL;
        }
        if ((long long)s->crop.width * s->crop.height > SR_MAX_PIXELS) {
            snprintf(rule, sizeof rule, "crop.width x crop.height must be at most %ld pixels", SR_MAX_PIXELS);
            return sr_fail_rule(err, SR_ERR_RANGE, "crop.width", rule, "%d x %d", s->crop.width,
                                s->crop.height);
        }
    } else if (s->crop.x != 0 || s->crop.y != 0) {
        return sr_fail_rule(err, SR_ERR_RULE, s->crop.x != 0 ? "crop.x" : "crop.y",
                            "crop.x and crop.y must be 0 without a crop (crop.width = crop.height = 0)", "%s", "");
    } else if ((long long)s->camera.width * s->camera.height > SR_MAX_PIXELS) {
        char rule[96];
        snprintf(rule, sizeof rule, "camera.width x camera.height must be at most %ld pixels", SR_MAX_PIXELS);
        return sr_fail_rule(err, SR_ERR_RANGE, "camera.width", rule,
                            "%d x %d; render a larger image in tiles with crop", s->camera.width,
                            s->camera.height);
    }
    if (s->sky.kind == SR_SKY_IMAGE && s->sky.image[0] == '\0')
        return sr_fail_rule(err, SR_ERR_RULE, "sky.image", "sky.image must name a stored sky when sky.kind is image",
                            "%s", "");
    if (s->sky.image[0] != '\0' && !is_sky_name(s->sky.image, sizeof s->sky.image)) {
        char shown[sizeof s->sky.image];
        quotable(shown, sizeof shown, s->sky.image, sizeof s->sky.image);
        return sr_fail_rule(err, SR_ERR_RULE, "sky.image",
                            "sky.image must match ^[A-Za-z0-9][A-Za-z0-9_.-]{0,62}$ and contain no \"..\"",
                            "\"%s\"", shown);
    }
    if (s->mode != SR_MODE_TABLE && s->mode != SR_MODE_DIRECT)
        return sr_fail(err, SR_ERR_TYPE, "mode", "mode must be table or direct");
    if (!(s->output >= SR_OUTPUT_IMAGE && s->output <= SR_OUTPUT_REDSHIFT))
        return sr_fail(err, SR_ERR_TYPE, "output",
                       "output must be image, order, steps, hamiltonian, error, status or redshift");
    if (s->output == SR_OUTPUT_REDSHIFT && s->disk.kind == SR_DISK_NONE)
        return sr_fail_rule(err, SR_ERR_RULE, "output", "output redshift shows a disk: it needs disk.kind thin",
                            "%s", "");
    sr_status dst = validate_disk(s, err);
    if (dst != SR_OK)
        return dst;
    if ((dst = validate_motion(s, err)) != SR_OK)
        return dst;
    if (s->sky.kind == SR_SKY_UNIFORM && !(s->sky.temperature >= SR_SKY_T_MIN && s->sky.temperature <= SR_SKY_T_MAX))
        return sr_fail_range(err, "sky.temperature", SR_SKY_T_MIN, SR_SKY_T_MAX, 0, "K", "%.15g", s->sky.temperature);
    if (!(s->table_tolerance > 0 && isfinite(s->table_tolerance)))
        return sr_fail_range(err, "table_tolerance", 0, INFINITY, 1, "rad", "%.15g", s->table_tolerance);
    return sr_integration_validate(&s->integrator, err);
}

void sr_scene_window(const sr_scene *s, int *x, int *y, int *width, int *height)
{
    const int cropped = s->crop.width > 0 && s->crop.height > 0;
    if (x)
        *x = cropped ? s->crop.x : 0;
    if (y)
        *y = cropped ? s->crop.y : 0;
    if (width)
        *width = cropped ? s->crop.width : s->camera.width;
    if (height)
        *height = cropped ? s->crop.height : s->camera.height;
}

sr_mode sr_scene_effective_mode(const sr_scene *s, const char **reason)
{
    if (reason)
        *reason = NULL;
    if (s->mode == SR_MODE_TABLE && s->integrator.frame == SR_FRAME_GLOBAL) {
        if (reason)
            *reason = "integrator.frame global is traced per pixel: a deflection table lives in one orbit plane";
        return SR_MODE_DIRECT;
    }
    if (s->mode == SR_MODE_TABLE && sr_output_is_diagnostic(s->output)) {
        if (reason)
            *reason = "output steps, hamiltonian, error and status are per traced ray: rendered direct";
        return SR_MODE_DIRECT;
    }
    /* the disk's patches are drawn through the node rays' states, which a
     * closed form does not have; its crossings it answers per ray */
    if (s->mode == SR_MODE_TABLE && s->disk.kind != SR_DISK_NONE && s->integrator.method &&
        (s->integrator.method->flags & SR_METHOD_CLOSED_FORM)) {
        if (reason)
            *reason = "the closed form's table carries no disk (no states to draw it from): rendered direct";
        return SR_MODE_DIRECT;
    }
    return s->mode;
}

const char *sr_mode_name(sr_mode m) { return m == SR_MODE_DIRECT ? "direct" : "table"; }

const char *sr_output_name(sr_output o)
{
    static const char *const names[] = {"image", "order", "steps", "hamiltonian", "error", "status", "redshift"};
    return o >= SR_OUTPUT_IMAGE && o <= SR_OUTPUT_REDSHIFT ? names[o] : "image";
}

/* ------------------------------------------------------------ the ladder */

static const double LADDER_PI = 3.14159265358979323846;
/* The frame spans 2.5 epsilon_k: the aim point sits 1.25 epsilon_k from the
 * left border, just beyond which is the shadow's edge. */
#define LADDER_SPAN 2.5
/* epsilon_0 is fixed on this rung, deep enough that every half-turn shrinks
 * the image by e^pi to 1e-4 (measured: the ratios converge to 23.141 by k = 4). */
#define LADDER_ANCHOR 6

typedef struct {
    double rg, r0, R, beta_c;
} ladder_eye;

/* The exact swept angle of the ray at beta_c + eps; NaN unless it escapes. */
static double ladder_swept(const ladder_eye *e, double eps)
{
    double beta = e->beta_c + eps;
    double b = e->r0 * fabs(sin(beta)) / sqrt(1.0 - e->rg / e->r0), swept;
    if (sr_exact_swept(e->rg, e->r0, e->R, b, cos(beta) <= 0, &swept) != SR_RAY_ESCAPED)
        return NAN;
    return swept;
}

static void cross3(const double a[3], const double b[3], double out[3])
{
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

sr_status sr_ladder_scene(const sr_scene *base, int k, sr_scene *out, sr_ladder_rung *rung, sr_error *err)
{
    if (k < 0 || k > SR_LADDER_MAX_RUNG)
        return sr_fail_range(err, "rungs", 0, SR_LADDER_MAX_RUNG, 0,
                             "(deeper images are thinner than double precision resolves)", "%d", k);
    return sr_ladder_scene_at(base, k, out, rung, err);
}

/* epsilon where the exact swept angle is target (swept falls as eps grows:
 * bisect on ln eps); NaN if no ray from this eye winds that far. */
static double eps_for_swept(const ladder_eye *e, double target)
{
    double lo = log(1e-13), hi = log(LADDER_PI - e->beta_c); /* beta runs from beta_c to pi */
    while (isnan(ladder_swept(e, exp(lo))) && lo < hi) /* from the first ray `exact` decides */
        lo += 0.5;
    if (!(ladder_swept(e, exp(lo)) > target))
        return NAN;
    for (int it = 0; it < 200 && hi - lo > 1e-15; it++) {
        double mid = 0.5 * (lo + hi), sw = ladder_swept(e, exp(mid));
        if (sw > target)
            lo = mid;
        else
            hi = mid;
    }
    return exp(0.5 * (lo + hi));
}

static ladder_eye eye_of(const sr_scene *base)
{
    return (ladder_eye){base->rg, base->observer.r, base->sky.radius, sr_critical_angle(base->rg, base->observer.r)};
}

static sr_status ladder_checks(const sr_scene *base, sr_error *err)
{
    sr_status st = sr_scene_validate(base, err);
    if (st != SR_OK)
        return st;
    if (!(base->rg > 0))
        return sr_fail_rule(err, SR_ERR_RULE, "rg", "the ladder zooms toward the shadow's edge: rg must be > 0", "%s",
                            "");
    return SR_OK;
}

/* base framed on the aim point eps outside the shadow's edge. */
static sr_status aim_at(const sr_scene *base, const ladder_eye *e, double eps, sr_scene *out, sr_error *err)
{
    const double DEG = LADDER_PI / 180.0;
    if (eps > 0.5 * (LADDER_PI - e->beta_c))
        eps = 0.5 * (LADDER_PI - e->beta_c); /* shallow rungs of an observer with a narrow escape cone */
    double P[3], th = base->observer.theta * DEG, ph = base->observer.phi * DEG;
    P[0] = sin(th) * cos(ph);
    P[1] = sin(th) * sin(ph);
    P[2] = cos(th);
    double hole[3] = {-P[0], -P[1], -P[2]}, side[3];
    cross3(hole, base->camera.up, side); /* the right-hand side of a camera looking at the hole */
    double n = sqrt(side[0] * side[0] + side[1] * side[1] + side[2] * side[2]);
    if (!(n > 1e-9)) {
        const double x[3] = {1, 0, 0}, y[3] = {0, 1, 0};
        cross3(hole, fabs(hole[0]) < 0.9 ? x : y, side);
        n = sqrt(side[0] * side[0] + side[1] * side[1] + side[2] * side[2]);
    }
    double beta = e->beta_c + eps;
    *out = *base;
    for (int i = 0; i < 3; i++)
        out->camera.forward[i] = cos(beta) * hole[i] + sin(beta) * side[i] / n;
    out->camera.forward_set = 1;
    out->camera.fov = fmin(LADDER_SPAN * eps / DEG, 150.0);
    return sr_scene_validate(out, err);
}

sr_status sr_ladder_scene_at(const sr_scene *base, double k, sr_scene *out, sr_ladder_rung *rung, sr_error *err)
{
    sr_status st = ladder_checks(base, err);
    if (st != SR_OK)
        return st;
    if (!(k >= 0 && k <= SR_LADDER_MAX_RUNG))
        return sr_fail_range(err, "rungs", 0, SR_LADDER_MAX_RUNG, 0,
                             "(deeper images are thinner than double precision resolves)", "%g", k);
    ladder_eye e = eye_of(base);
    /* epsilon_0 from where the exact swept angle is (anchor + 1/2) pi */
    double anchor = eps_for_swept(&e, (LADDER_ANCHOR + 0.5) * LADDER_PI);
    if (isnan(anchor))
        return sr_fail(err, SR_ERR_RULE, "observer.r", "no ray from observer.r = %g winds %d half-turns", e.r0,
                       LADDER_ANCHOR);
    double eps = anchor * exp(LADDER_PI * (LADDER_ANCHOR - k));
    if ((st = aim_at(base, &e, eps, out, err)) != SR_OK)
        return st;
    if (rung) {
        rung->rung = (int)floor(k);
        rung->epsilon = fmin(eps, 0.5 * (LADDER_PI - e.beta_c));
        rung->fov = out->camera.fov;
        rung->centre_order = ladder_swept(&e, rung->epsilon) / LADDER_PI;
    }
    return SR_OK;
}

sr_status sr_zoom_scene(const sr_scene *base, double from, double to, double f, sr_scene *out, sr_error *err)
{
    sr_status st = ladder_checks(base, err);
    if (st != SR_OK)
        return st;
    ladder_eye e = eye_of(base);
    double a = eps_for_swept(&e, (from + 0.5) * LADDER_PI), b = eps_for_swept(&e, (to + 0.5) * LADDER_PI);
    if (isnan(a) || isnan(b))
        return sr_fail(err, SR_ERR_RULE, "observer.r", "no ray from observer.r = %g winds %g half-turns", e.r0,
                       to + 0.5);
    return aim_at(base, &e, a * pow(b / a, f), out, err);
}

const char *sr_sky_kind_name(sr_sky_kind k)
{
    switch (k) {
    case SR_SKY_STARS: return "stars";
    case SR_SKY_BSC: return "bsc";
    case SR_SKY_FOUR_COLOR: return "four-color";
    case SR_SKY_GRID: return "grid";
    case SR_SKY_IMAGE: return "image";
    case SR_SKY_UNIFORM: return "uniform";
    }
    return "unknown";
}
