/* params.c — THE parameter table: every scene field once, with its type,
 * unit, range, help and where it lives in sr_scene, plus the one reader and
 * writer per type (JSON and text) that everything else goes through.
 * Defaults are not repeated here: they are sr_scene_defaults' (the core). */
#include <ctype.h>
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "params_impl.h"

/* ---------------------------------------------------------------- the rows */

/* Where a row's value lives in sr_scene, and as which C type. */
typedef enum {
    AT_DOUBLE,
    AT_INT,
    AT_LONG,
    AT_VEC3,     /* double[3]; set_offset names the "is set" flag if nullable */
    AT_CHARS,    /* char[size], NUL-terminated */
    AT_ENUM,     /* a C enum of the core (an int): sr_sky_kind, sr_frame, sr_mode, ... */
    AT_METHOD    /* const sr_method *, from the registry */
} slot_kind;

typedef struct {
    sr_param p; /* first: sr_param_at hands out &row.p */
    slot_kind kind;
    size_t offset;     /* offsetof(sr_scene, member) */
    size_t size;       /* AT_CHARS: capacity */
    size_t set_offset; /* nullable AT_VEC3: offsetof the int flag */
    /* A field that follows another when not given (p.follows): storing a
     * value sets the int at given_offset; follow(rg) is its value otherwise. */
    size_t given_offset;
    double (*follow)(double rg);
} row;

#define AT(member) offsetof(sr_scene, member)
#define SIZE_OF(member) sizeof(((sr_scene *)0)->member)

static const char *const sky_kinds[] = {"stars", "bsc", "four-color", "grid", "image", "uniform", NULL};
static const char *const motions[] = {"static", "orbit", "infall", "velocity", NULL};
static const char *const frames[] = {"planar", "global", NULL};
static const char *const step_policies[] = {"fixed", "hybrid", NULL};
static const char *const modes[] = {"table", "direct", NULL};
static const char *const outputs[] = {"image", "order", "steps", "hamiltonian", "error", "status", "redshift", NULL};
static const char *const disk_kinds[] = {"none", "thin", NULL};
static const char *const emissions[] = {"page-thorne", "uniform", "checker", NULL};
static const char *const opacities[] = {"opaque", "transparent", NULL};
static const char *const film_paths[] = {"orbit", "infall", "zoom", "turn", NULL};

/* A person's name for each choice, in the same order (the page shows them). */
static const char *const sky_labels[] = {"Star field", "Bright Star Catalogue", "Four-colour test sky",
                                         "15° grid", "Stored panorama", "Uniform glow (blackbody)", NULL};
static const char *const motion_labels[] = {"At rest", "In a circular orbit", "Falling in", "Moving at a velocity", NULL};
static const char *const film_path_labels[] = {"Orbit", "Falling in", "Zoom", "Turn round", NULL};
static const char *const frame_labels[] = {"Each ray's orbit plane", "Full spherical chart", NULL};
static const char *const step_labels[] = {"Fixed step", "Smaller near the hole (hybrid)", NULL};
static const char *const mode_labels[] = {"Deflection table", "Every pixel traced", NULL};
static const char *const output_labels[] = {"The picture", "Image order (half-turns)", "Steps per ray",
                                            "Hamiltonian error |H|", "Error against exact",
                                            "How each ray ended", "Disk redshift g", NULL};
static const char *const disk_kind_labels[] = {"No disk", "Thin disk", NULL};
static const char *const emission_labels[] = {"Page-Thorne (hottest near the hole)", "One temperature",
                                              "Checkerboard (geometry)", NULL};
static const char *const opacity_labels[] = {"Opaque", "Transparent (optically thin)", NULL};

/* One row per field, one line per row where it fits. */
/* clang-format off */
static const row rows[] = {
    {.p = {.path = "rg", .type = SR_PARAM_NUMBER, .unit = "length", .min = 0, .max = 1e6,
           .help = "Schwarzschild radius rg = 2GM/c^2, the unit of every length here "
                   "when it is 1; 0 gives flat space and straight rays."},
     .kind = AT_DOUBLE, .offset = AT(rg)},
    {.p = {.path = "observer.r", .type = SR_PARAM_NUMBER, .unit = "length", .min = 0, .max = 1e9,
           .min_exclusive = 1,
           .help = "Observer's Schwarzschild radial coordinate; must be greater than rg."},
     .kind = AT_DOUBLE, .offset = AT(observer.r)},
    {.p = {.path = "observer.theta", .type = SR_PARAM_NUMBER, .unit = "deg", .min = 0, .max = 180,
           .help = "Observer's colatitude: 0 on the +z axis, 90 in the equatorial plane."},
     .kind = AT_DOUBLE, .offset = AT(observer.theta)},
    {.p = {.path = "observer.phi", .type = SR_PARAM_NUMBER, .unit = "deg", .min = -360, .max = 360,
           .help = "Observer's longitude about the z axis, from +x toward +y."},
     .kind = AT_DOUBLE, .offset = AT(observer.phi)},
    {.p = {.path = "observer.motion", .type = SR_PARAM_ENUM, .unit = "", .choices = motions, .labels = motion_labels,
           .help = "static: at rest in the hole's frame; orbit: a circular geodesic moving along z x r-hat at "
                   "v = sqrt(M/(r - 2M)) (needs observer.r > 1.5 rg, not at a pole); infall: radial free fall "
                   "from rest at infinity, v = sqrt(rg/r) inward; velocity: observer.velocity. Speeds are the "
                   "static observer's; the camera looks from the moving frame (aberration and Doppler)."},
     .kind = AT_ENUM, .offset = AT(observer.motion)},
    {.p = {.path = "observer.velocity", .type = SR_PARAM_VEC3, .unit = "c", .min = -1, .max = 1,
           .nullable = 1,
           .help = "The eye's velocity [vx, vy, vz] in the hole's axes as the static observer there measures "
                   "it, |v| < 1; only with observer.motion velocity (required there), otherwise null."},
     .kind = AT_VEC3, .offset = AT(observer.velocity), .set_offset = AT(observer.velocity_set)},
    {.p = {.path = "camera.forward", .type = SR_PARAM_VEC3, .unit = "", .min = -1e6, .max = 1e6,
           .nullable = 1,
           .help = "Viewing direction [x, y, z] in the hole's Cartesian axes, any length; "
                   "null looks straight at the hole."},
     .kind = AT_VEC3, .offset = AT(camera.forward), .set_offset = AT(camera.forward_set)},
    {.p = {.path = "camera.up", .type = SR_PARAM_VEC3, .unit = "", .min = -1e6, .max = 1e6,
           .help = "Which way is up in the image, [x, y, z] in the hole's axes; "
                   "if parallel to forward the camera uses [1, 0, 0]."},
     .kind = AT_VEC3, .offset = AT(camera.up)},
    {.p = {.path = "camera.fov", .type = SR_PARAM_NUMBER, .unit = "deg", .min = 0, .max = 179.9,
           .min_exclusive = 1, .help = "Horizontal field of view of the pinhole camera."},
     .kind = AT_DOUBLE, .offset = AT(camera.fov)},
    {.p = {.path = "camera.width", .type = SR_PARAM_INT, .unit = "px", .min = 1, .max = 16384,
           .help = "Image width; width x height is also capped as a whole."},
     .kind = AT_INT, .offset = AT(camera.width)},
    {.p = {.path = "camera.height", .type = SR_PARAM_INT, .unit = "px", .min = 1, .max = 16384,
           .help = "Image height; width x height is also capped as a whole."},
     .kind = AT_INT, .offset = AT(camera.height)},
    {.p = {.path = "camera.samples", .type = SR_PARAM_INT, .unit = "", .min = 1, .max = SR_MAX_SAMPLES,
           .help = "Antialiasing: n x n rays per pixel, averaged."},
     .kind = AT_INT, .offset = AT(camera.samples)},
    {.p = {.path = "camera.exposure", .type = SR_PARAM_NUMBER, .unit = "stops", .min = -SR_EXPOSURE_MAX,
           .max = SR_EXPOSURE_MAX,
           .help = "Exposure for emitted light (the disk, and the star skies stars and bsc), in stops: at 0 a "
                   "blackbody at disk.temperature seen unshifted has luminance 1 before the tone curve, and the "
                   "stars are as the sky gives them; each stop doubles both. Never automatic."},
     .kind = AT_DOUBLE, .offset = AT(camera.exposure)},
    {.p = {.path = "sky.kind", .type = SR_PARAM_ENUM, .unit = "", .choices = sky_kinds, .labels = sky_labels,
           .help = "Background: embedded star field, Yale Bright Star Catalogue, "
                   "the paper's four-colour sky, a 15-degree grid, a stored image (those three are painted "
                   "maps of direction: never shifted), or uniform: an isotropic blackbody at sky.temperature, "
                   "light that a moving or deep eye sees shifted."},
     .kind = AT_ENUM, .offset = AT(sky.kind)},
    {.p = {.path = "sky.radius", .type = SR_PARAM_NUMBER, .unit = "length", .min = 0, .max = 1e12,
           .min_exclusive = 1, .nullable = 1,
           .help = "Radius of the sky sphere where escaping rays are read; must be greater "
                   "than observer.r; null (text: inf) puts the sky at infinity."},
     .kind = AT_DOUBLE, .offset = AT(sky.radius)},
    {.p = {.path = "sky.image", .type = SR_PARAM_STRING, .unit = "", .min = 0, .max = 63,
           .pattern = SR_SKY_NAME_PATTERN,
           .help = "Name of a stored equirectangular sky for kind image: a letter or digit, "
                   "then letters, digits, '_', '.' or '-'."},
     .kind = AT_CHARS, .offset = AT(sky.image), .size = SIZE_OF(sky.image)},
    {.p = {.path = "sky.temperature", .type = SR_PARAM_NUMBER, .unit = "K", .min = SR_SKY_T_MIN,
           .max = SR_SKY_T_MAX,
           .help = "sky.kind uniform: the blackbody's temperature as a static observer at the sky sphere "
                   "sees it; the eye sees it at s T (s: the gravitational and Doppler shift). At "
                   "camera.exposure 0 it has luminance 1 before the tone curve when s = 1."},
     .kind = AT_DOUBLE, .offset = AT(sky.temperature)},
    {.p = {.path = "disk.kind", .type = SR_PARAM_ENUM, .unit = "", .choices = disk_kinds, .labels = disk_kind_labels,
           .help = "none: no disk (nothing computed); thin: a geometrically thin disk in the hole's "
                   "equatorial plane z = 0, matter on prograde circular orbits about +z."},
     .kind = AT_ENUM, .offset = AT(disk.kind)},
    {.p = {.path = "disk.inner", .type = SR_PARAM_NUMBER, .unit = "length", .min = 0, .max = 1e9,
           .min_exclusive = 1, .follows = "rg",
           .help = "Inner radius of the disk's annulus. Not given, it is 3 rg (the innermost stable "
                   "circular orbit) and follows rg; given, it is an absolute length."},
     .kind = AT_DOUBLE, .offset = AT(disk.inner), .given_offset = AT(disk.inner_given),
     .follow = sr_default_disk_inner},
    {.p = {.path = "disk.outer", .type = SR_PARAM_NUMBER, .unit = "length", .min = 0, .max = 1e9,
           .min_exclusive = 1, .follows = "rg",
           .help = "Outer radius of the disk's annulus. Not given, it is 15 rg and follows rg; given, it "
                   "is an absolute length."},
     .kind = AT_DOUBLE, .offset = AT(disk.outer), .given_offset = AT(disk.outer_given),
     .follow = sr_default_disk_outer},
    {.p = {.path = "disk.emission", .type = SR_PARAM_ENUM, .unit = "", .choices = emissions, .labels = emission_labels,
           .help = "page-thorne: the Page-Thorne flux, each point a blackbody at T(r) ~ F(r)^(1/4); "
                   "uniform: every point a blackbody at disk.temperature in its own frame (the picture "
                   "shows only the redshift); checker: painted bands every 1 rg in r and 15 deg in phi."},
     .kind = AT_ENUM, .offset = AT(disk.emission)},
    {.p = {.path = "disk.temperature", .type = SR_PARAM_NUMBER, .unit = "K", .min = SR_DISK_T_MIN,
           .max = SR_DISK_T_MAX,
           .help = "The hottest emitter-frame temperature of the Page-Thorne profile (over r >= the "
                   "ISCO, whatever disk.inner), or the temperature everywhere for uniform."},
     .kind = AT_DOUBLE, .offset = AT(disk.temperature)},
    {.p = {.path = "disk.opacity", .type = SR_PARAM_ENUM, .unit = "", .choices = opacities, .labels = opacity_labels,
           .help = "opaque: a ray ends at its first crossing inside the annulus; transparent: optically "
                   "thin, every crossing inside adds its light and the ray goes on to the sky."},
     .kind = AT_ENUM, .offset = AT(disk.opacity)},
    {.p = {.path = "integrator.method", .type = SR_PARAM_ENUM, .unit = "", .choices = NULL,
           .help = "Integrator from the registry (`symray integrators` describes each)."},
     .kind = AT_METHOD, .offset = AT(integrator.method)},
    {.p = {.path = "integrator.frame", .type = SR_PARAM_ENUM, .unit = "", .choices = frames, .labels = frame_labels,
           .help = "planar: integrate in each ray's own orbit plane; "
                   "global: the full spherical chart (has poles)."},
     .kind = AT_ENUM, .offset = AT(integrator.frame)},
    {.p = {.path = "integrator.tau", .type = SR_PARAM_NUMBER, .unit = "length", .min = 0, .max = SR_MAX_TAU,
           .min_exclusive = 1, .follows = "rg", .per_unit_from = "integrator.method",
           .help = "Step in the affine parameter: the fixed step, the hybrid policy's base "
                   "step, or an adaptive method's first step. Not given, it is the method's own "
                   "step times rg (TAU in `symray integrators`, tau_rg in GET /v1/integrators) and "
                   "follows rg and the method; given, it is an absolute length."},
     .kind = AT_DOUBLE, .offset = AT(integrator.tau), .given_offset = AT(tau_given), .follow = sr_default_tau},
    {.p = {.path = "integrator.step", .type = SR_PARAM_ENUM, .unit = "", .choices = step_policies, .labels = step_labels,
           .help = "fixed: every step is tau (symplectic); hybrid: tau near the hole, "
                   "growing with r far out."},
     .kind = AT_ENUM, .offset = AT(integrator.step)},
    {.p = {.path = "integrator.tolerance", .type = SR_PARAM_NUMBER, .unit = "", .min = SR_TOLERANCE_MIN,
           .max = SR_TOLERANCE_MAX,
           .help = "Local error tolerance of adaptive methods."},
     .kind = AT_DOUBLE, .offset = AT(integrator.tolerance)},
    {.p = {.path = "integrator.iteration_tolerance", .type = SR_PARAM_NUMBER, .unit = "",
           .min = SR_ITERATION_TOLERANCE_MIN, .max = SR_ITERATION_TOLERANCE_MAX,
           .help = "Fixed-point tolerance of implicit methods."},
     .kind = AT_DOUBLE, .offset = AT(integrator.iteration_tolerance)},
    {.p = {.path = "integrator.max_iterations", .type = SR_PARAM_INT, .unit = "", .min = 1,
           .max = SR_MAX_ITERATIONS,
           .help = "Fixed-point iterations allowed per step of implicit methods."},
     .kind = AT_INT, .offset = AT(integrator.max_iterations)},
    {.p = {.path = "integrator.max_steps", .type = SR_PARAM_INT, .unit = "steps", .min = 1,
           .max = SR_MAX_STEPS,
           .help = "Step budget per ray; a ray that spends it ends as max-steps."},
     .kind = AT_LONG, .offset = AT(integrator.max_steps)},
    {.p = {.path = "mode", .type = SR_PARAM_ENUM, .unit = "", .choices = modes, .labels = mode_labels,
           .help = "table: trace one deflection table per observer, then look every pixel up "
                   "(fast, exact to table_tolerance); direct: trace every pixel's ray (the paper's way; "
                   "frame global always renders direct)."},
     .kind = AT_ENUM, .offset = AT(mode)},
    {.p = {.path = "output", .type = SR_PARAM_ENUM, .unit = "", .choices = outputs, .labels = output_labels,
           .help = "image: the sky as seen; order: each pixel coloured by how many half-turns "
                   "floor(swept / 180 deg) its light made around the hole, with a legend. Diagnostics, "
                   "always rendered direct, each pixel the max over its samples on a fixed log scale "
                   "(a legend bar that says what it shows, labelled in log10), the shadow black, magenta if not finite: steps: "
                   "steps per ray, 1 to 1e6, 10 bands per decade; hamiltonian: max |H| along the ray, "
                   "1e-16 to 1, 2 per decade; error: angle (rad) between the sky point and exact's, "
                   "1e-16 to 1, 2 per decade, grey where a ray failed, ran out of steps or is "
                   "undecided; status: a colour per fate and reason (the worst sample's), its legend naming "
                   "each (an image too narrow for the names shows the sr_ray_reason codes: 1 sky, 2 tail, 3 photon-sphere, 4-9 failures: horizon, pole, "
                   "step-too-large, non-finite, no-convergence, step-underflow; 10 knife-edge, "
                   "11 step-limit, 12 inaccurate: error estimate past 1e-4 rad). redshift: disk pixels by g = nu_obs / nu_emit on a fixed log scale "
                   "0.25 to 2, with a legend (needs a disk)."},
     .kind = AT_ENUM, .offset = AT(output)},
    {.p = {.path = "table_tolerance", .type = SR_PARAM_NUMBER, .unit = "rad", .min = 1e-13, .max = 1e-2,
           .help = "Mode table: refine until the interpolation error at traced mid-points is below "
                   "this, in radians for rays with b/b_c - 1 >= 1e-5, growing like 1e-5/(b/b_c - 1) "
                   "closer to the edge (the accuracy bar's shape)."},
     .kind = AT_DOUBLE, .offset = AT(table_tolerance)},
    {.p = {.path = "crop.x", .type = SR_PARAM_INT, .unit = "px", .min = 0, .max = 16383,
           .help = "Left edge of the window rendered, in pixels of the full image (0: left); "
                   "0 without a crop."},
     .kind = AT_INT, .offset = AT(crop.x)},
    {.p = {.path = "crop.y", .type = SR_PARAM_INT, .unit = "px", .min = 0, .max = 16383,
           .help = "Top edge of the window rendered, in pixels of the full image (0: top); "
                   "0 without a crop."},
     .kind = AT_INT, .offset = AT(crop.y)},
    {.p = {.path = "crop.width", .type = SR_PARAM_INT, .unit = "px", .min = 0, .max = 16384,
           .help = "Width of the window rendered (the output's width); crop.x + crop.width <= "
                   "camera.width. 0 (with crop.height 0): no crop, the whole image. Tiles stitch into "
                   "exactly the whole image's pixels; pixel and cost limits count the crop."},
     .kind = AT_INT, .offset = AT(crop.width)},
    {.p = {.path = "crop.height", .type = SR_PARAM_INT, .unit = "px", .min = 0, .max = 16384,
           .help = "Height of the window rendered (the output's height); crop.y + crop.height <= "
                   "camera.height. 0 (with crop.width 0): no crop."},
     .kind = AT_INT, .offset = AT(crop.height)},
    {.p = {.path = "animation.path", .type = SR_PARAM_ENUM, .unit = "", .choices = film_paths, .labels = film_path_labels,
           .help = "A film's path (GET /v1/animation.webp, symray animate; still renders take the defaults): "
                   "orbit: once round the eye's circular orbit (frames equally spaced in orbital angle, the "
                   "camera fixed in the eye's local frame); infall: radial free fall from observer.r to "
                   "animation.to_r (equal steps of the eye's proper time); zoom: a static eye zooming toward "
                   "the shadow's edge from rung animation.from_rung for animation.rungs rungs (a rung is "
                   "e^pi, as symray ladder), looping seamlessly; turn: the camera's yaw once round."},
     .kind = AT_ENUM, .offset = AT(animation.path)},
    {.p = {.path = "animation.frames", .type = SR_PARAM_INT, .unit = "", .min = 2, .max = SR_FILM_MAX_FRAMES,
           .help = "Frames in the film."},
     .kind = AT_INT, .offset = AT(animation.frames)},
    {.p = {.path = "animation.fps", .type = SR_PARAM_INT, .unit = "1/s", .min = 1, .max = SR_FILM_MAX_FPS,
           .help = "Frames per second when the film plays."},
     .kind = AT_INT, .offset = AT(animation.fps)},
    {.p = {.path = "animation.to_r", .type = SR_PARAM_NUMBER, .unit = "length", .min = 0, .max = 1e9,
           .min_exclusive = 1, .follows = "rg",
           .help = "Infall only: where the fall ends, greater than rg and less than observer.r. Not given, it "
                   "is 1.1 rg and follows rg; given, it is an absolute length."},
     .kind = AT_DOUBLE, .offset = AT(animation.to_r), .given_offset = AT(animation.to_r_given),
     .follow = sr_default_film_to_r},
    {.p = {.path = "animation.from_rung", .type = SR_PARAM_INT, .unit = "", .min = SR_FILM_MIN_RUNG,
           .max = SR_LADDER_MAX_RUNG,
           .help = "Zoom only: the first frame's rung (from 3, where each rung's e^pi has converged)."},
     .kind = AT_INT, .offset = AT(animation.from_rung)},
    {.p = {.path = "animation.rungs", .type = SR_PARAM_INT, .unit = "", .min = 2, .max = SR_LADDER_MAX_RUNG,
           .help = "Zoom only: how many rungs the film zooms, even (the same stars return every second "
                   "rung, so the last frame leads back into the first); from_rung + rungs at most the "
                   "ladder's deepest rung."},
     .kind = AT_INT, .offset = AT(animation.rungs)},
    {.p = {.path = "animation.quality", .type = SR_PARAM_INT, .unit = "", .min = 0, .max = 100,
           .help = "Lossy WebP quality (ignored when animation.lossless)."},
     .kind = AT_INT, .offset = AT(animation.quality)},
    {.p = {.path = "animation.lossless", .type = SR_PARAM_BOOL, .unit = "",
           .help = "Encode the film's frames losslessly."},
     .kind = AT_INT, .offset = AT(animation.lossless)},
};
/* clang-format on */

#define N_ROWS (sizeof rows / sizeof rows[0])

int sr_param_is_film(const sr_param *p) { return p && strncmp(p->path, "animation.", 10) == 0; }

size_t sr_param_count(void)
{
    return N_ROWS;
}

const sr_param *sr_param_at(size_t i)
{
    return i < N_ROWS ? &rows[i].p : NULL;
}

const sr_param *sr_param_find(const char *path)
{
    if (!path)
        return NULL;
    for (size_t i = 0; i < N_ROWS; i++)
        if (strcmp(rows[i].p.path, path) == 0)
            return &rows[i].p;
    return NULL;
}

/* The row behind p, or NULL if p is not one of ours. */
static const row *row_of(const sr_param *p)
{
    for (size_t i = 0; i < N_ROWS; i++)
        if (&rows[i].p == p)
            return &rows[i];
    return NULL;
}

static void *slot(const row *r, sr_scene *s)
{
    return (char *)s + r->offset;
}
static const void *cslot(const row *r, const sr_scene *s)
{
    return (const char *)s + r->offset;
}

static long int_value(const row *r, const sr_scene *s)
{
    return r->kind == AT_LONG ? *(const long *)cslot(r, s) : *(const int *)cslot(r, s);
}

/* Length of an AT_CHARS field (its array may, in a broken scene, lack a NUL). */
static size_t chars_len(const row *r, const sr_scene *s)
{
    const char *str = cslot(r, s), *end = memchr(str, '\0', r->size);
    return end ? (size_t)(end - str) : r->size;
}

/* Nullable VEC3: is the vector set (camera.forward_set)? Others always are. */
static int vec_is_set(const row *r, const sr_scene *s)
{
    return !r->p.nullable || *(const int *)((const char *)s + r->set_offset) != 0;
}

/* ------------------------------------------------------------- choices */

size_t sr_param_choice_count(const sr_param *p)
{
    if (!p || p->type != SR_PARAM_ENUM)
        return 0;
    if (!p->choices)
        return sr_method_count();
    size_t n = 0;
    while (p->choices[n])
        n++;
    return n;
}

const char *sr_param_choice_at(const sr_param *p, size_t i)
{
    if (i >= sr_param_choice_count(p))
        return NULL;
    if (!p->choices) {
        const sr_method *m = sr_method_at(i);
        return m ? m->name : NULL;
    }
    return p->choices[i];
}

const char *sr_param_choice_label(const sr_param *p, size_t i)
{
    if (i >= sr_param_choice_count(p) || !p->labels)
        return NULL;
    return p->labels[i];
}

/* The choice index of the enum value stored in s (SIZE_MAX if none). */
static size_t stored_choice(const row *r, const sr_scene *s)
{
    switch (r->kind) {
    case AT_ENUM: return (size_t) * (const int *)cslot(r, s);
    case AT_METHOD: {
        const sr_method *m = *(const sr_method *const *)cslot(r, s);
        for (size_t i = 0; m && i < sr_method_count(); i++)
            if (sr_method_at(i) == m)
                return i;
        return SIZE_MAX;
    }
    default: return SIZE_MAX;
    }
}

static void store_choice(const row *r, sr_scene *s, size_t i)
{
    switch (r->kind) {
    case AT_ENUM: *(int *)slot(r, s) = (int)i; break;
    case AT_METHOD: *(const sr_method **)slot(r, s) = sr_method_at(i); break;
    default: break;
    }
}

/* ------------------------------------------------------------ formatting */

/* Shortest %g that reads back to v (so messages say "0.1", not 0.10000000000000001). */
static void format_number(char *buf, size_t n, double v)
{
    for (int prec = 15; prec <= 17; prec++) {
        snprintf(buf, n, "%.*g", prec, v);
        if (strtod(buf, NULL) == v)
            return;
    }
}

/* Appends to buf[n] at *len, never overflowing; *len tracks the full length. */
static void append(char *buf, size_t n, size_t *len, const char *text)
{
    size_t t = strlen(text);
    if (*len < n) {
        size_t room = n - *len - 1;
        memcpy(buf + *len, text, t < room ? t : room);
        buf[*len + (t < room ? t : room)] = '\0';
    }
    *len += t;
}

static int choices_text(const sr_param *p, char *buf, size_t n)
{
    size_t len = 0;
    if (n)
        buf[0] = '\0';
    for (size_t i = 0; i < sr_param_choice_count(p); i++) {
        if (i)
            append(buf, n, &len, ", ");
        append(buf, n, &len, sr_param_choice_at(p, i));
    }
    return (int)len;
}

int sr_param_range_text(const sr_param *p, char *buf, size_t n)
{
    if (!p)
        return snprintf(buf, n, "%s", "");
    switch (p->type) {
    case SR_PARAM_ENUM: return choices_text(p, buf, n);
    case SR_PARAM_STRING: return snprintf(buf, n, "at most %.0f characters", p->max);
    case SR_PARAM_INT: return snprintf(buf, n, "[%.0f, %.0f]", p->min, p->max);
    case SR_PARAM_BOOL: return snprintf(buf, n, "true | false");
    default: return snprintf(buf, n, "%c%g, %g]", p->min_exclusive ? '(' : '[', p->min, p->max);
    }
}

/* A user's text fit to quote in a message: printable ASCII ('?' for other
 * bytes, so the message stays valid UTF-8), cut at 40 bytes with "...". */
static void quote_input(char *out, size_t cap, const char *in, size_t len)
{
    size_t o = 0, max = 40;
    if (cap < 8)
        return;
    out[o++] = '"';
    for (size_t i = 0; i < len && i < max && o + 5 < cap; i++) {
        unsigned char c = (unsigned char)in[i];
        out[o++] = (c >= 0x20 && c < 0x7f && c != '"' && c != '\\') ? (char)c : '?';
    }
    if (len > max && o + 5 < cap) {
        memcpy(out + o, "...", 3);
        o += 3;
    }
    out[o++] = '"';
    out[o] = '\0';
}

/* "a number", "an integer", "one of a, b" ... as in "camera.fov must be a number". */
static void expected_text(const sr_param *p, char *buf, size_t n)
{
    char choices[200];
    switch (p->type) {
    case SR_PARAM_NUMBER:
        snprintf(buf, n, "%s", p->nullable ? "a number or null (infinity)" : "a number");
        break;
    case SR_PARAM_INT: snprintf(buf, n, "an integer"); break;
    case SR_PARAM_VEC3:
        snprintf(buf, n, "%s", p->nullable ? "an array of 3 numbers or null" : "an array of 3 numbers");
        break;
    case SR_PARAM_ENUM:
        choices_text(p, choices, sizeof choices);
        snprintf(buf, n, "one of %s", choices);
        break;
    case SR_PARAM_STRING: snprintf(buf, n, "a string"); break;
    case SR_PARAM_BOOL: snprintf(buf, n, "true or false"); break;
    }
}

static sr_status type_error(const sr_param *p, const char *got, sr_error *err)
{
    char want[224];
    expected_text(p, want, sizeof want);
    return sr_fail(err, SR_ERR_TYPE, p->path, "%s must be %s (got %s)", p->path, want, got);
}

/* ------------------------------------------------------------ checking */

/* A value on its way in, decoded from JSON or text but not yet checked. */
typedef struct {
    int is_null;
    double x[3];     /* NUMBER, INT: x[0]; VEC3: all three */
    size_t choice;   /* ENUM */
    const char *str; /* STRING (not NUL-terminated) */
    size_t len;
} value;

static int in_range(const sr_param *p, double x)
{
    if (p->min_exclusive ? !(x > p->min) : !(x >= p->min))
        return 0;
    return x <= p->max;
}

/* A row's unit as a sentence says it after a number ("" for lengths: they
 * are in the scene's own unit). */
static const char *unit_words(const char *unit)
{
    static const struct {
        const char *unit, *words;
    } WORDS[] = {{"deg", "degrees"}, {"px", "pixels"}, {"length", ""}, {"1/s", "per second"}};
    for (size_t i = 0; i < sizeof WORDS / sizeof WORDS[0]; i++)
        if (strcmp(unit, WORDS[i].unit) == 0)
            return WORDS[i].words;
    return unit;
}

/* "camera.fov must be greater than 0 and at most 179.9 degrees (got 500)."
 * (error.c words the bounds); a vector's bounds are each component's. */
static sr_status range_error(const sr_param *p, double x, sr_error *err)
{
    char got[32], tail[64];
    format_number(got, sizeof got, x);
    const char *unit = unit_words(p->unit);
    snprintf(tail, sizeof tail, "%s%s%s%s", unit, unit[0] && (p->type == SR_PARAM_VEC3 || p->nullable) ? " " : "",
             p->type == SR_PARAM_VEC3 ? "in each component" : "", p->nullable ? "(or null for infinity)" : "");
    return sr_fail_range(err, p->path, p->min, p->max, p->min_exclusive, tail, "%s", got);
}

static sr_status check_and_store_value(const row *r, const value *v, sr_scene *s, sr_error *err);

/* Checks v against the row and writes it; s is untouched on error. Then
 * keeps the fields that follow others in step (a tau not given follows rg). */
static sr_status check_and_store(const row *r, const value *v, sr_scene *s, sr_error *err)
{
    sr_status st = check_and_store_value(r, v, s, err);
    if (st == SR_OK) {
        if (r->p.follows)
            *(int *)((char *)s + r->given_offset) = 1;
        sr_scene_sync_follows(s);
    }
    return st;
}

static sr_status check_and_store_value(const row *r, const value *v, sr_scene *s, sr_error *err)
{
    const sr_param *p = &r->p;
    double x = v->x[0];
    char got[32];

    switch (p->type) {
    case SR_PARAM_NUMBER:
        if (v->is_null) /* only nullable rows decode null: sky.radius */
            x = INFINITY;
        else if (!in_range(p, x))
            return range_error(p, x, err);
        *(double *)slot(r, s) = x;
        return SR_OK;

    case SR_PARAM_INT:
        if (x != floor(x)) {
            format_number(got, sizeof got, x);
            return sr_fail(err, SR_ERR_TYPE, p->path, "%s must be an integer (got %s)", p->path, got);
        }
        if (!in_range(p, x))
            return range_error(p, x, err);
        if (r->kind == AT_LONG)
            *(long *)slot(r, s) = (long)x;
        else
            *(int *)slot(r, s) = (int)x;
        return SR_OK;

    case SR_PARAM_VEC3: {
        double *dst = slot(r, s);
        if (!v->is_null)
            for (int i = 0; i < 3; i++)
                if (!in_range(p, v->x[i]))
                    return range_error(p, v->x[i], err);
        for (int i = 0; i < 3; i++)
            dst[i] = v->is_null ? 0.0 : v->x[i];
        if (p->nullable)
            *(int *)((char *)s + r->set_offset) = !v->is_null;
        return SR_OK;
    }

    case SR_PARAM_ENUM: store_choice(r, s, v->choice); return SR_OK;

    case SR_PARAM_BOOL: *(int *)slot(r, s) = v->x[0] != 0; return SR_OK;

    case SR_PARAM_STRING:
        if (v->len > (size_t)p->max || v->len >= r->size || memchr(v->str, '\0', v->len))
            return sr_fail_range(err, p->path, 0, p->max, 0, "characters long", "%zu", v->len);
        memset(slot(r, s), 0, r->size);
        memcpy(slot(r, s), v->str, v->len);
        return SR_OK;
    }
    return sr_fail(err, SR_ERR_INTERNAL, p->path, "%s has an unknown type", p->path);
}

/* The index of name[len] among p's choices, or SIZE_MAX. */
static size_t find_choice(const sr_param *p, const char *name, size_t len)
{
    for (size_t i = 0; i < sr_param_choice_count(p); i++) {
        const char *c = sr_param_choice_at(p, i);
        if (c && strlen(c) == len && memcmp(c, name, len) == 0)
            return i;
    }
    return SIZE_MAX;
}

/* ------------------------------------------------------------------ JSON */

const char *sr_json_type_name(const json_t *v)
{
    switch (json_typeof(v)) {
    case JSON_OBJECT: return "object";
    case JSON_ARRAY: return "array";
    case JSON_STRING: return "string";
    case JSON_INTEGER:
    case JSON_REAL: return "number";
    case JSON_TRUE:
    case JSON_FALSE: return "boolean";
    case JSON_NULL: return "null";
    }
    return "?";
}

sr_status sr_param_apply_json(const sr_param *p, const json_t *j, sr_scene *s, sr_error *err)
{
    const row *r = row_of(p);
    value v = {0};
    char got[64];

    if (!r || !j || !s)
        return sr_fail(err, SR_ERR_INTERNAL, p ? p->path : "", "internal: not a parameter row");
    snprintf(got, sizeof got, "%s", sr_json_type_name(j));
    if (json_is_null(j) && p->nullable && p->type != SR_PARAM_STRING) {
        v.is_null = 1;
        return check_and_store(r, &v, s, err);
    }
    switch (p->type) {
    case SR_PARAM_NUMBER:
    case SR_PARAM_INT:
        if (!json_is_number(j))
            return type_error(p, got, err);
        v.x[0] = json_number_value(j);
        break;
    case SR_PARAM_VEC3:
        if (!json_is_array(j) || json_array_size(j) != 3) {
            if (json_is_array(j))
                snprintf(got, sizeof got, "an array of %zu", json_array_size(j));
            return type_error(p, got, err);
        }
        for (size_t i = 0; i < 3; i++) {
            const json_t *c = json_array_get(j, i);
            if (!json_is_number(c)) {
                snprintf(got, sizeof got, "%s at index %zu", sr_json_type_name(c), i);
                return type_error(p, got, err);
            }
            v.x[i] = json_number_value(c);
        }
        break;
    case SR_PARAM_ENUM:
        if (!json_is_string(j))
            return type_error(p, got, err);
        v.choice = find_choice(p, json_string_value(j), json_string_length(j));
        if (v.choice == SIZE_MAX) {
            quote_input(got, sizeof got, json_string_value(j), json_string_length(j));
            return type_error(p, got, err);
        }
        break;
    case SR_PARAM_STRING:
        if (!json_is_string(j))
            return type_error(p, got, err);
        v.str = json_string_value(j);
        v.len = json_string_length(j);
        break;
    case SR_PARAM_BOOL:
        if (!json_is_boolean(j))
            return type_error(p, got, err);
        v.x[0] = json_is_true(j);
        break;
    }
    return check_and_store(r, &v, s, err);
}

static json_t *number_json(double x)
{
    return isfinite(x) ? json_real(x == 0.0 ? 0.0 : x) : json_null();
}

json_t *sr_param_get_json(const sr_param *p, const sr_scene *s)
{
    const row *r = row_of(p);
    if (!r || !s)
        return NULL;
    switch (p->type) {
    case SR_PARAM_NUMBER: return number_json(*(const double *)cslot(r, s));
    case SR_PARAM_INT: return json_integer((json_int_t)int_value(r, s));
    case SR_PARAM_BOOL: return json_boolean(int_value(r, s) != 0);
    case SR_PARAM_VEC3: {
        const double *x = cslot(r, s);
        if (!vec_is_set(r, s))
            return json_null();
        json_t *a = json_array();
        for (int i = 0; a && i < 3; i++)
            if (json_array_append_new(a, number_json(x[i])) != 0) {
                json_decref(a);
                a = NULL;
            }
        return a;
    }
    case SR_PARAM_ENUM: {
        const char *name = sr_param_choice_at(p, stored_choice(r, s));
        return name ? json_string(name) : json_null();
    }
    case SR_PARAM_STRING: {
        const char *str = cslot(r, s);
        size_t len = chars_len(r, s);
        json_t *j = json_stringn(str, len);
        if (!j) { /* not UTF-8 (a scene built in code): the canonical form shows '?' */
            char safe[256];
            size_t i = 0;
            for (; i < len && i + 1 < sizeof safe; i++)
                safe[i] = ((unsigned char)str[i] < 0x80) ? str[i] : '?';
            j = json_stringn(safe, i);
        }
        return j;
    }
    }
    return NULL;
}

/* ------------------------------------------------------------------ text */

/* One number in the JSON grammar (optional '+', no hex, no nan/inf) spanning
 * exactly text[0..len); 1 on success. */
static int parse_number(const char *text, size_t len, double *out)
{
    char buf[64];
    size_t i = 0;
    if (len == 0 || len >= sizeof buf)
        return 0;
    memcpy(buf, text, len);
    buf[len] = '\0';
    if (buf[i] == '+' || buf[i] == '-')
        i++;
    size_t digits = 0;
    while (isdigit((unsigned char)buf[i]))
        i++, digits++;
    if (buf[i] == '.') {
        i++;
        while (isdigit((unsigned char)buf[i]))
            i++, digits++;
    }
    if (digits == 0)
        return 0;
    if (buf[i] == 'e' || buf[i] == 'E') {
        i++;
        if (buf[i] == '+' || buf[i] == '-')
            i++;
        if (!isdigit((unsigned char)buf[i]))
            return 0;
        while (isdigit((unsigned char)buf[i]))
            i++;
    }
    if (i != len)
        return 0;
    *out = strtod(buf, NULL); /* overflow gives +-inf: a range error later */
    return 1;
}

static int is_blank(char c)
{
    return c == ' ' || c == '\t' || c == '\n' || c == '\r';
}

/* text[*b..*e) without surrounding blanks. */
static void trim(const char *text, size_t *b, size_t *e)
{
    while (*b < *e && is_blank(text[*b]))
        (*b)++;
    while (*e > *b && is_blank(text[*e - 1]))
        (*e)--;
}

static int equals_nocase(const char *a, size_t len, const char *word)
{
    if (strlen(word) != len)
        return 0;
    for (size_t i = 0; i < len; i++)
        if (tolower((unsigned char)a[i]) != word[i])
            return 0;
    return 1;
}

sr_status sr_param_apply_text(const sr_param *p, const char *text, sr_scene *s, sr_error *err)
{
    const row *r = row_of(p);
    value v = {0};
    char got[64];

    if (!r || !text || !s)
        return sr_fail(err, SR_ERR_INTERNAL, p ? p->path : "", "internal: not a parameter row");
    size_t b = 0, e = strlen(text);
    trim(text, &b, &e);
    const char *t = text + b;
    size_t len = e - b;
    quote_input(got, sizeof got, t, len);

    if (p->nullable && equals_nocase(t, len, "null")) {
        v.is_null = 1;
        return check_and_store(r, &v, s, err);
    }
    switch (p->type) {
    case SR_PARAM_NUMBER:
        if (p->nullable && (equals_nocase(t, len, "inf") || equals_nocase(t, len, "+inf") ||
                            equals_nocase(t, len, "infinity"))) {
            v.is_null = 1; /* nullable numbers: null is infinity */
            break;
        }
        /* fall through */
    case SR_PARAM_INT:
        if (!parse_number(t, len, &v.x[0]))
            return type_error(p, got, err);
        break;
    case SR_PARAM_VEC3: {
        if (len >= 2 && t[0] == '[' && t[len - 1] == ']') {
            t++;
            len -= 2;
        }
        size_t start = 0;
        for (int i = 0; i < 3; i++) {
            size_t end = start;
            while (end < len && t[end] != ',')
                end++;
            if ((i < 2) != (end < len)) /* need exactly two commas */
                return type_error(p, got, err);
            size_t cb = start, ce = end;
            trim(t, &cb, &ce);
            if (!parse_number(t + cb, ce - cb, &v.x[i]))
                return type_error(p, got, err);
            start = end + 1;
        }
        break;
    }
    case SR_PARAM_ENUM:
        v.choice = find_choice(p, t, len);
        if (v.choice == SIZE_MAX)
            return type_error(p, got, err);
        break;
    case SR_PARAM_STRING:
        v.str = t;
        v.len = len;
        break;
    case SR_PARAM_BOOL:
        if (equals_nocase(t, len, "true"))
            v.x[0] = 1;
        else if (!equals_nocase(t, len, "false"))
            return type_error(p, got, err);
        break;
    }
    return check_and_store(r, &v, s, err);
}

static int number_text(char *buf, size_t n, double x)
{
    char tmp[32];
    if (isinf(x) && x > 0)
        return snprintf(buf, n, "inf");
    format_number(tmp, sizeof tmp, x == 0.0 ? 0.0 : x);
    return snprintf(buf, n, "%s", tmp);
}

int sr_param_get_text(const sr_param *p, const sr_scene *s, char *buf, size_t n)
{
    const row *r = row_of(p);
    if (!r || !s)
        return snprintf(buf, n, "%s", "");
    switch (p->type) {
    case SR_PARAM_NUMBER: return number_text(buf, n, *(const double *)cslot(r, s));
    case SR_PARAM_INT: return snprintf(buf, n, "%ld", int_value(r, s));
    case SR_PARAM_BOOL: return snprintf(buf, n, "%s", int_value(r, s) ? "true" : "false");
    case SR_PARAM_VEC3: {
        const double *x = cslot(r, s);
        char c[3][32];
        if (!vec_is_set(r, s))
            return snprintf(buf, n, "null");
        for (int i = 0; i < 3; i++)
            number_text(c[i], sizeof c[i], x[i]);
        return snprintf(buf, n, "%s,%s,%s", c[0], c[1], c[2]);
    }
    case SR_PARAM_ENUM: {
        const char *name = sr_param_choice_at(p, stored_choice(r, s));
        return snprintf(buf, n, "%s", name ? name : "null");
    }
    case SR_PARAM_STRING: {
        const char *str = cslot(r, s);
        return snprintf(buf, n, "%.*s", (int)chars_len(r, s), str);
    }
    }
    return snprintf(buf, n, "%s", "");
}

int sr_param_is_default(const sr_param *p, const sr_scene *s)
{
    const row *r = row_of(p);
    if (!r || !s)
        return 0;
    if (r->p.follows) /* a following field: its own default is whatever it follows */
        return !*(const int *)((const char *)s + r->given_offset);
    char text[512], def[512];
    sr_param_get_text(p, s, text, sizeof text);
    sr_param_default_text(p, def, sizeof def);
    return strcmp(text, def) == 0;
}

double sr_param_follow_value(const sr_param *p, double x)
{
    const row *r = row_of(p);
    return r && r->follow ? r->follow(x) : NAN;
}

int sr_param_default_text(const sr_param *p, char *buf, size_t n)
{
    sr_scene d;
    sr_scene_defaults(&d);
    return sr_param_get_text(p, &d, buf, n);
}

/* -------------------------------------------------------------- equality */

int sr_param_equal(const sr_param *p, const sr_scene *a, const sr_scene *b)
{
    const row *r = row_of(p);
    if (!r || !a || !b)
        return 0;
    switch (p->type) {
    case SR_PARAM_NUMBER: return *(const double *)cslot(r, a) == *(const double *)cslot(r, b);
    case SR_PARAM_INT:
    case SR_PARAM_BOOL: return int_value(r, a) == int_value(r, b);
    case SR_PARAM_VEC3: {
        const double *x = cslot(r, a), *y = cslot(r, b);
        if (vec_is_set(r, a) != vec_is_set(r, b))
            return 0;
        if (!vec_is_set(r, a))
            return 1; /* unset: the components mean nothing */
        return x[0] == y[0] && x[1] == y[1] && x[2] == y[2];
    }
    case SR_PARAM_ENUM: return stored_choice(r, a) == stored_choice(r, b);
    case SR_PARAM_STRING:
        return chars_len(r, a) == chars_len(r, b) && memcmp(cslot(r, a), cslot(r, b), chars_len(r, a)) == 0;
    }
    return 0;
}

int sr_param_scenes_equal(const sr_scene *a, const sr_scene *b)
{
    for (size_t i = 0; i < N_ROWS; i++)
        if (!sr_param_equal(&rows[i].p, a, b))
            return 0;
    return 1;
}
