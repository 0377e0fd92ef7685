/* render.c — the render loop: every sample's sky point found (looked up in the
 * observer's deflection table, or traced per pixel in mode direct; a moving
 * eye's direction first mapped to the static frame, observer.c) and
 * coloured (the sky, light at its shift s for the uniform sky and the disk,
 * or the order map and its legend; or, traced per pixel, a diagnostic:
 * steps, max |H|, error against `exact` or status, on a fixed scale with its
 * legend bar); a line sky (four-color, grid) is read with each sample's
 * footprint on it (sr_sky_footprint), from the table's stretch of the sky;
 * a star sky's stars are points drawn over each finished row (stars.c). OpenMP over rows; a
 * pixel depends only on the scene and the pixel, and the counters are integer
 * sums, so the bytes are the same for any thread count. Progress is reported
 * from one thread; a cancel flag is polled per row (per pixel where pixels
 * are traced). The per-pixel pass never
 * allocates.
 */
#include <math.h>
#include <omp.h>
#include <stdio.h>
#include <string.h>

#include "disk.h"
#include "pairs.h"
#include "stars.h"
#include "table.h"

static const double PI = 3.14159265358979323846;

/* Output order's colours: neighbouring orders differ in hue and lightness,
 * none is black (the shadow) or magenta (a failed ray). */
static const uint8_t ORDER_PALETTE[SR_ORDER_COLOURS][3] = {
    {68, 119, 170},  /* 0: blue, the sky seen directly */
    {204, 187, 68},  /* 1: yellow, inside the Einstein ring */
    {238, 102, 119}, /* 2: red */
    {102, 204, 238}, /* 3: cyan */
    {34, 136, 51},   /* 4: green */
    {238, 119, 51},  /* 5: orange */
    {170, 51, 119},  /* 6: wine */
    {0, 153, 136},   /* 7: teal */
    {255, 255, 255}, /* 8: white */
    {150, 100, 50},  /* 9: brown */
    {180, 180, 255}, /* 10: lavender */
    {128, 128, 128}, /* 11 and beyond: grey */
};

void sr_order_colour(int order, uint8_t rgb[3])
{
    int k = order < 0 ? 0 : order >= SR_ORDER_COLOURS ? SR_ORDER_COLOURS - 1 : order;
    memcpy(rgb, ORDER_PALETTE[k], 3);
}

/* Half-turns around the hole: floor(swept / pi), never negative (a ray
 * looking straight away sweeps 0, which rounding may make -1e-16). */
static int order_of(double swept)
{
    double k = floor(swept / PI);
    return k > 0 ? (k < 1e6 ? (int)k : 1000000) : 0;
}

/* ------------------------------------------------------ diagnostics' colours */

/* The diagnostic ramp, dark blue to dark red through cyan, green and yellow
 * (Google's Turbo at 15 evenly spaced points), linearly interpolated. */
#define RAMP_STOPS 15
static const uint8_t RAMP[RAMP_STOPS][3] = {
    {48, 18, 59},   {65, 69, 171},  {70, 117, 237}, {57, 162, 252}, {27, 207, 212},
    {36, 236, 166}, {97, 252, 108}, {164, 252, 59}, {209, 232, 52}, {243, 198, 58},
    {254, 155, 45}, {243, 99, 21},  {217, 56, 6},   {177, 26, 1},   {122, 4, 3},
};

void sr_diag_band_colour(int k, int n, uint8_t rgb[3])
{
    if (n < 1)
        n = 1;
    k = k < 0 ? 0 : k >= n ? n - 1 : k;
    double x = (k + 0.5) / n * (RAMP_STOPS - 1);
    int i = (int)x;
    if (i >= RAMP_STOPS - 1)
        i = RAMP_STOPS - 2;
    double f = x - i;
    for (int ch = 0; ch < 3; ch++)
        rgb[ch] = (uint8_t)(RAMP[i][ch] + f * (RAMP[i + 1][ch] - RAMP[i][ch]) + 0.5);
}

/* Output redshift's scale: g on a log scale from 0.25 to 2, 4 bands an octave. */
#define REDSHIFT_LO 0.25
#define REDSHIFT_OCTAVES 3
#define REDSHIFT_PER_OCTAVE 4
#define REDSHIFT_BANDS (REDSHIFT_OCTAVES * REDSHIFT_PER_OCTAVE)
/* Output order with a disk: the sky's orders at this brightness, the disk's at full. */
#define ORDER_SKY_DIM 0.4f
static const float REDSHIFT_SKY[3] = {40 / 255.0f, 40 / 255.0f, 40 / 255.0f}; /* no disk there */

static int redshift_band(double g)
{
    double k = floor(log2(g / REDSHIFT_LO) * REDSHIFT_PER_OCTAVE);
    return k < 0 ? 0 : k >= REDSHIFT_BANDS ? REDSHIFT_BANDS - 1 : (int)k;
}

/* Band k's colour: the diagnostic ramp reversed, so blueshift (g > 1) is
 * blue and redshift red. */
static void redshift_colour(int k, uint8_t rgb[3])
{
    sr_diag_band_colour(REDSHIFT_BANDS - 1 - k, REDSHIFT_BANDS, rgb);
}

/* Output status's colour per sr_ray_reason (the header lists them). */
#define REASONS 13
static const uint8_t STATUS_PALETTE[REASONS][3] = {
    {255, 0, 255},   /* none (not a fate a ray ends with) */
    {68, 119, 170},  /* sky: escaped to r = R */
    {102, 204, 238}, /* tail: escaped to infinity */
    {0, 0, 0},       /* photon-sphere: captured */
    {204, 51, 17},   /* horizon: failed */
    {255, 0, 255},   /* pole: failed */
    {238, 119, 51},  /* step-too-large: failed */
    {238, 51, 119},  /* non-finite: failed */
    {204, 187, 68},  /* no-convergence: failed */
    {170, 51, 119},  /* step-underflow: failed */
    {80, 80, 80},    /* knife-edge: undecided */
    {255, 255, 255}, /* step-limit: max-steps */
    {255, 221, 0},   /* inaccurate: escaped or captured, error estimate past 1e-4 rad */
};

void sr_status_colour(sr_ray_reason reason, uint8_t rgb[3])
{
    int k = (int)reason >= 0 && (int)reason < REASONS ? (int)reason : 0;
    memcpy(rgb, STATUS_PALETTE[k], 3);
}

/* How bad a sample's fate is, for the status of a supersampled pixel. */
static int severity(sr_ray_status st, sr_ray_reason reason)
{
    static const int rank[] = {[SR_RAY_ESCAPED] = 0, [SR_RAY_CAPTURED] = 1, [SR_RAY_UNDECIDED] = 2,
                               [SR_RAY_MAX_STEPS] = 3, [SR_RAY_FAILED] = 4};
    int r = (int)st >= 0 && (int)st <= SR_RAY_UNDECIDED ? rank[st] : 4;
    return r * REASONS + ((int)reason >= 0 && (int)reason < REASONS ? (int)reason : 0);
}

static const uint8_t DIAG_GREY[3] = {128, 128, 128}, DIAG_MAGENTA[3] = {255, 0, 255};

/* An output's log scale: [lo, hi), m bands per decade, n bands in all. */
typedef struct {
    double lo;
    int m, n;
} diag_scale;

static diag_scale scale_of(sr_output o)
{
    double lo, hi;
    int m;
    switch (o) {
    case SR_OUTPUT_STEPS: lo = SR_DIAG_STEPS_LO, hi = SR_DIAG_STEPS_HI, m = SR_DIAG_STEPS_PER_DECADE; break;
    case SR_OUTPUT_HAMILTONIAN: lo = SR_DIAG_H_LO, hi = SR_DIAG_H_HI, m = SR_DIAG_H_PER_DECADE; break;
    default: lo = SR_DIAG_ERROR_LO, hi = SR_DIAG_ERROR_HI, m = SR_DIAG_ERROR_PER_DECADE; break;
    }
    return (diag_scale){.lo = lo, .m = m, .n = (int)lround(m * log10(hi / lo))};
}

/* The band of finite v on the scale; each band's lower edge lo 10^(k/m) is
 * checked against v itself, so log10's rounding cannot move v across one. */
static int diag_band(double v, const diag_scale *sc)
{
    if (!(v >= sc->lo))
        return 0;
    int k = (int)floor(sc->m * log10(v / sc->lo));
    k = k < 0 ? 0 : k >= sc->n ? sc->n - 1 : k;
    if (k > 0 && v < sc->lo * pow(10.0, (double)k / sc->m))
        k--;
    else if (k + 1 < sc->n && v >= sc->lo * pow(10.0, (double)(k + 1) / sc->m))
        k++;
    return k;
}

typedef struct {
    const sr_scene *scene;
    const sr_sky *sky;
    sr_camera cam;
    sr_ray_setup setup;
    double e1[3];         /* the observer's unit position vector */
    sr_mode mode;
    const sr_table *table; /* mode table; NULL when every pixel is in the shadow */
    int x0, y0, cw, ch;    /* the window drawn (sr_scene_window), in full-image pixels */
    const volatile int *cancel; /* the caller's flag (sr_render_control), or NULL */
    int disk;                   /* the scene has a disk */
    disk_shading shading;
    float sky_gain; /* 2^camera.exposure for the diffuse light of the skies that emit it (stars, bsc); 1 otherwise */
    /* A moving eye (cam.moving): mode table maps each sample's direction to
     * the static frame by sr_aberrate, traced samples start from the eye's
     * own frame (observer.c), so the two modes check each other. */
    sr_observer_frame frame;
    /* sky.kind uniform: light, shifted per sample by s = D sqrt(1 - rg/R) / sqrt(1 - rg/r_o) */
    int uniform_sky;
    const sr_colour_table *colours;
    double sky_scale; /* 2^exposure / Y(sky.temperature) */
    /* A star sky in output image: its stars are points (stars.c), drawn
     * over each row; the per-sample pass reads only its diffuse part. */
    int point_stars;
    star_field stars;
    /* A sky that draws lines (sr_sky_draws_lines) in output image: each
     * sample's footprint on it (sr_sky_footprint), from the stretch of the
     * sky in a table (mode table: the scene's; direct: `exact`'s, as for
     * point stars) and the pixel's span, pixel_span (rad, at the centre). */
    int lines;
    const sr_table *line_table;
    double pixel_span;
} render_ctx;

/* The static-frame direction d of the sample the eye sees along d_cam, as
 * a traced ray starts it (from the eye's tetrad); returns D. */
static double traced_direction(const render_ctx *c, const double d_cam[3], double d[3])
{
    if (!c->cam.moving) {
        memcpy(d, d_cam, 3 * sizeof *d);
        return 1.0;
    }
    return sr_observer_frame_direction(&c->frame, d_cam, d);
}

/* The footprint on a line sky of the sample the camera sees along d_cam,
 * whose static-frame direction d lands at sky point S, the sky stretched
 * there by st (sr_table_sample_batch's stretch: m_r along the ray's plane,
 * m_t across it). The pixel spans pixel_span (d_cam . forward) of camera
 * angle (its tangential size off the axis; a moving eye's aberration is not
 * counted); across a parallel (along theta-hat) and a meridian (phi-hat)
 * the sky then spans p |(m_r n_r, m_t n_t)|, n_t = theta-hat . t-hat =
 * -t_z / sin theta with t-hat = e1 x d / |e1 x d| the plane's normal. */
static void footprint_of(const render_ctx *c, const double d_cam[3], const double d[3], const double S[3],
                         const double st[2], sr_sky_footprint *fp)
{
    const double *e1 = c->e1, *f = c->cam.forward;
    double tx = e1[1] * d[2] - e1[2] * d[1], ty = e1[2] * d[0] - e1[0] * d[2], tz = e1[0] * d[1] - e1[1] * d[0];
    double q = (tx * tx + ty * ty + tz * tz) * (S[0] * S[0] + S[1] * S[1]); /* |e1 x d|^2 sin^2 theta */
    double c2 = q > 0 ? tz * tz / q : 1.0;                                     /* n_t^2: its sign is not needed */
    c2 = c2 < 1 ? c2 : 1;
    const double p = c->pixel_span * (d_cam[0] * f[0] + d_cam[1] * f[1] + d_cam[2] * f[2]);
    const double r2 = st[0] * st[0], t2 = st[1] * st[1];
    fp->theta = p * sqrt((1 - c2) * r2 + c2 * t2);
    fp->phi = p * sqrt(c2 * r2 + (1 - c2) * t2);
    fp->n = c->scene->camera.samples;
}

/* A traced sample's footprint (mode direct): the stretch from line_table
 * at its static-frame direction d; NULL (sr_sky_sample's point footprint)
 * where that table has no escaping ray there. */
static const sr_sky_footprint *traced_footprint(const render_ctx *c, const double d_cam[3], const double d[3],
                                                const sr_ray_result *res, sr_sky_footprint *fp)
{
    if (!c->lines || !c->line_table || res->status != SR_RAY_ESCAPED)
        return NULL;
    double sky[1][3], swept[1], st[1][2], worst = -1;
    sr_ray_status fate[1];
    sr_table_sample_batch(c->line_table, c->e1, 1, (const double (*)[3])d, sky, swept, fate, &worst, st);
    if (fate[0] != SR_RAY_ESCAPED)
        return NULL;
    footprint_of(c, d_cam, d, res->sky, st[0], fp);
    return fp;
}

/* Traced rows poll the cancel flag per pixel too: one pixel of a slow scene
 * can take tens of ms, a row of them tens of seconds past a deadline. */
static int cancel_raised(const render_ctx *c) { return c->cancel && *c->cancel; }

/* A sky colour at the scene's exposure (sky_gain), clipped at white;
 * exposure 0 leaves every sky's pixels as they were. */
static void expose(const render_ctx *c, float rgb[3])
{
    if (c->sky_gain != 1.0f)
        for (int k = 0; k < 3; k++)
            rgb[k] = fminf(1.0f, rgb[k] * c->sky_gain);
}

/* Whether shade's colour for an escaped sample is the glow under the point
 * stars (sr_sky_sample_diffuse), which the batch paths read a batch at a time. */
static int sky_is_glow(const render_ctx *c)
{
    return c->point_stars && !c->uniform_sky && c->scene->output != SR_OUTPUT_ORDER;
}

/* What a sample shows for its fate: the sky (or its order's colour; the
 * uniform sky's light at its shift, doppler being the sample's D), black
 * for the hole (captured, and undecided rays hugging the photon sphere),
 * magenta where the method broke down, so an error is never passed off as sky. */
static void shade(const render_ctx *c, sr_ray_status st, const double sky[3], double swept, double doppler,
                  const sr_sky_footprint *fp, float rgb[3])
{
    switch (st) {
    case SR_RAY_ESCAPED:
        if (c->uniform_sky && c->scene->output != SR_OUTPUT_ORDER) {
            const sr_scene *s = c->scene;
            const double T = sr_sky_shift(s->rg, s->observer.r, s->sky.radius, doppler) * s->sky.temperature;
            sr_colour_toned(c->colours, log(T), c->sky_scale, rgb);
        } else if (c->scene->output == SR_OUTPUT_ORDER) {
            int order = order_of(swept);
            const uint8_t *p = ORDER_PALETTE[order < SR_ORDER_COLOURS ? order : SR_ORDER_COLOURS - 1];
            for (int k = 0; k < 3; k++)
                rgb[k] = p[k] / 255.0f;
        } else {
            if (c->point_stars) /* the stars are drawn as points over the row, at their exposure (stars.c) */
                sr_sky_sample_diffuse(c->sky, sky, rgb);
            else
                sr_sky_sample_footprint(c->sky, sky, fp, rgb);
            expose(c, rgb);
        }
        return;
    case SR_RAY_CAPTURED:
    case SR_RAY_UNDECIDED:
        rgb[0] = rgb[1] = rgb[2] = 0;
        return;
    case SR_RAY_MAX_STEPS:
    case SR_RAY_FAILED:
        rgb[0] = 1;
        rgb[1] = 0;
        rgb[2] = 1;
        return;
    }
}

/* shade for a batch of samples with no disk and no footprints: the point
 * stars' glow under the escaped ones read as one batch (its texels
 * prefetched together: sr_sky_sample_diffuse_batch), the rest one by one.
 * The same colours as shade's, bit for bit. */
static void shade_batch(const render_ctx *c, int m, const sr_ray_status *fate, const double (*sky)[3],
                        const double *swept, const double *doppler, float (*rgb)[3])
{
    int k = 0;
    if (sky_is_glow(c)) {
        unsigned char escaped[SR_TABLE_BATCH];
        for (k = 0; k < m; k++)
            escaped[k] = fate[k] == SR_RAY_ESCAPED;
        sr_sky_sample_diffuse_batch(c->sky, m, sky, escaped, rgb);
        for (k = 0; k < m; k++) {
            if (!escaped[k])
                shade(c, fate[k], sky[k], swept[k], doppler[k], NULL, rgb[k]);
            else
                expose(c, rgb[k]);
        }
        return;
    }
    for (; k < m; k++)
        shade(c, fate[k], sky[k], swept[k], doppler[k], NULL, rgb[k]);
}

/* ------------------------------------------------------------ the disk */

/* What a sample's disk crossings show (rep: the sample's ray along
 * direction d, with a hit): opaque, the first crossing inside the annulus
 * is the pixel; transparent, every crossing inside adds its light, screened
 * over what lies behind (under). rgb: display values. */
static void shade_disk(const render_ctx *c, const double d[3], const sr_disk_report *rep, const float under[3],
                       float rgb[3])
{
    const sr_scene *s = c->scene;
    const sr_disk_crossing *hit = &rep->crossing[rep->hit];
    if (s->output == SR_OUTPUT_REDSHIFT || s->output == SR_OUTPUT_ORDER) {
        uint8_t c8[3];
        if (s->output == SR_OUTPUT_REDSHIFT)
            redshift_colour(redshift_band(hit->g), c8);
        else
            sr_order_colour(hit->order, c8);
        for (int ch = 0; ch < 3; ch++)
            rgb[ch] = c8[ch] / 255.0f;
        return;
    }
    if (s->disk.emission == SR_EMISSION_CHECKER) {
        sr_disk_checker(s->rg, hit->r, sr_disk_crossing_phi(c->e1, d, hit->psi), rgb);
        return;
    }
    if (s->disk.opacity == SR_OPACITY_OPAQUE) { /* its light alone: one function of g T */
        sr_disk_display(&c->shading, s->rg, hit->r, hit->g, rgb);
        return;
    }
    double light[3] = {0, 0, 0};
    for (int k = rep->hit; k < rep->n; k++) {
        if (!rep->crossing[k].inside)
            continue;
        double l[3];
        sr_disk_light(&c->shading, s->rg, rep->crossing[k].r, rep->crossing[k].g, l);
        for (int ch = 0; ch < 3; ch++)
            light[ch] += l[ch];
    }
    for (int ch = 0; ch < 3; ch++) /* screened over what lies behind */
        rgb[ch] = 1.0f - (1.0f - under[ch]) * (1.0f - sr_tone(c->shading.colours, light[ch]));
}

/* A sample with a disk: the disk's crossings over what lies behind them
 * (the sky, or the shadow), which is not looked at where the disk hides it.
 * glow, if not NULL: the escaped sample's glow, read already with its batch
 * (sky_is_glow), which shade would read again. */
static void shade_with_disk(const render_ctx *c, const double d[3], const sr_ray_result *res, double doppler,
                            const sr_sky_footprint *fp, const float *glow, float rgb[3])
{
    const sr_scene *s = c->scene;
    sr_disk_report rep;
    sr_disk_report_from(&c->shading.eye, c->e1, d, res, doppler, &rep);
    const int hidden = rep.hit >= 0 && (s->disk.opacity == SR_OPACITY_OPAQUE || s->output != SR_OUTPUT_IMAGE ||
                                        s->disk.emission == SR_EMISSION_CHECKER);
    float under[3] = {0, 0, 0};
    if (!hidden && glow) {
        memcpy(under, glow, sizeof under);
        expose(c, under);
    } else if (!hidden) {
        shade(c, res->status, res->sky, res->swept, doppler, fp, under);
        if (s->output == SR_OUTPUT_REDSHIFT && res->status == SR_RAY_ESCAPED)
            for (int ch = 0; ch < 3; ch++)
                under[ch] = REDSHIFT_SKY[ch];
        if (s->output == SR_OUTPUT_ORDER && res->status == SR_RAY_ESCAPED) /* the same palette: the sky's dimmed */
            for (int ch = 0; ch < 3; ch++)
                under[ch] *= ORDER_SKY_DIM;
    }
    if (rep.hit < 0)
        memcpy(rgb, under, sizeof under);
    else
        shade_disk(c, d, &rep, under, rgb);
}

/* Rounds to the nearest byte (halves up: no libm call per channel), NaN to
 * 0. Clamped by two selects the compiler makes maxsd and minsd: a dark sky's
 * pixels would mispredict a branch on v > 0 every few pixels. */
static uint8_t to_byte(double v)
{
    v = v > 0 ? v : 0; /* NaN too */
    v = v < 1 ? v : 1;
    return (uint8_t)(v * 255.0 + 0.5);
}

/* Does any sample of the frame look outside the shadow? The view lies within
 * the corner's angle of the forward direction, so a frame whose widest angle
 * from the hole stays inside the shadow's edge (sr_edge_angle, with room for
 * rounding) needs no table. */
static int frame_leaves_shadow(const render_ctx *c)
{
    const sr_camera *cam = &c->cam;
    if (cam->moving) /* aberration moves the shadow's edge in the eye's frame */
        return 1;
    double hole_cos = -(cam->forward[0] * c->e1[0] + cam->forward[1] * c->e1[1] + cam->forward[2] * c->e1[2]);
    double to_hole = acos(hole_cos > 1 ? 1 : hole_cos < -1 ? -1 : hole_cos);
    double aspect = (double)cam->height / cam->width;
    double corner = atan(cam->tan_half_fov * sqrt(1.0 + aspect * aspect));
    double edge = sr_edge_angle(c->scene->rg, c->scene->observer.r, c->scene->sky.radius);
    return !(to_hole + corner < edge - 1e-9);
}

/* The camera's direction through image point (x, y) (sr_camera_direction's
 * convention) with the row's part, f + b up, worked out once per sample row
 * and one division per sample: the per-pixel pass is a few tens of ns. */
static void row_base(const sr_camera *cam, double y, double base[3])
{
    double b = cam->tan_half_fov * ((double)cam->height / cam->width) * (1.0 - 2.0 * y / cam->height);
    for (int k = 0; k < 3; k++)
        base[k] = cam->forward[k] + b * cam->up[k];
}

/* The unnormalised direction through image point x of the row base, and
 * its squared length: what sample_direction and sample_directions share. */
static inline double image_ray(const sr_camera *cam, const double base[3], double x, double d[3])
{
    double a = x * (2.0 * cam->tan_half_fov / cam->width) - cam->tan_half_fov; /* t (2x/W - 1) */
    for (int k = 0; k < 3; k++)
        d[k] = base[k] + a * cam->right[k];
    return d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
}

static inline void sample_direction(const sr_camera *cam, const double base[3], double x, double d[3])
{
    double inv = 1.0 / sqrt(image_ray(cam, base, x, d));
    for (int k = 0; k < 3; k++)
        d[k] *= inv;
}

/* The directions of m samples at image points x[k] on rows base[k], as
 * sample_direction gives them, their square roots and divides two at a
 * time (pairs.h: each lane the scalar IEEE result). */
static void sample_directions(const sr_camera *cam_in, int m, const double *const *base, const double *x,
                              double (*d)[3])
{
    /* a copy the stores to d cannot alias: image_ray's constants stay in
     * registers instead of being reloaded (and 2 t / W divided) per sample */
    const sr_camera cam_copy = *cam_in, *cam = &cam_copy;
    int k = 0;
    for (; k + 1 < m; k += 2) {
        double inv[2], len[2];
        sqrt2(image_ray(cam, base[k], x[k], d[k]), image_ray(cam, base[k + 1], x[k + 1], d[k + 1]), &len[0], &len[1]);
        divide2(1.0, len[0], 1.0, len[1], &inv[0], &inv[1]);
        for (int j = 0; j < 2; j++)
            for (int i = 0; i < 3; i++)
                d[k + j][i] *= inv[j];
    }
    for (; k < m; k++)
        sample_direction(cam, base[k], x[k], d[k]);
}

/* ------------------------------------------------------------ the legend */

/* 3x5 digits, one row of three bits per entry, top row first. */
static const uint8_t DIGITS[10][5] = {
    {7, 5, 5, 5, 7}, {2, 6, 2, 2, 7}, {7, 1, 7, 4, 7}, {7, 1, 7, 1, 7}, {5, 5, 7, 1, 1},
    {7, 4, 7, 1, 7}, {7, 4, 7, 5, 7}, {7, 1, 2, 2, 2}, {7, 5, 7, 5, 7}, {7, 5, 7, 1, 7},
};

/* Where legends are drawn: laid out on the full W x H image, written to the
 * window (ox, oy, cw, ch) that rgb8 holds, so a crop gets the whole
 * image's legend pixels that fall inside it. */
typedef struct {
    uint8_t *rgb8;
    int W, H;
    int ox, oy, cw, ch;
} canvas;

static void fill_rect(const canvas *cv, int x0, int y0, int w, int h, const uint8_t c[3])
{
    int ya = y0 > cv->oy ? y0 : cv->oy, yb = y0 + h < cv->oy + cv->ch ? y0 + h : cv->oy + cv->ch;
    int xa = x0 > cv->ox ? x0 : cv->ox, xb = x0 + w < cv->ox + cv->cw ? x0 + w : cv->ox + cv->cw;
    for (int y = ya; y < yb; y++)
        for (int x = xa; x < xb; x++)
            memcpy(cv->rgb8 + 3 * ((size_t)(y - cv->oy) * cv->cw + (x - cv->ox)), c, 3);
}

/* Capitals, 3x5 like the digits (a lower-case letter is drawn as its capital). */
static const uint8_t LETTERS[26][5] = {
    {2, 5, 7, 5, 5}, {6, 5, 6, 5, 6}, {3, 4, 4, 4, 3}, {6, 5, 5, 5, 6}, {7, 4, 6, 4, 7}, {7, 4, 6, 4, 4},
    {3, 4, 5, 5, 3}, {5, 5, 7, 5, 5}, {7, 2, 2, 2, 7}, {1, 1, 1, 5, 2}, {5, 5, 6, 5, 5}, {4, 4, 4, 4, 7},
    {5, 7, 7, 5, 5}, {6, 5, 5, 5, 5}, {2, 5, 5, 5, 2}, {6, 5, 6, 4, 4}, {2, 5, 5, 6, 3}, {6, 5, 6, 5, 5},
    {3, 4, 2, 1, 6}, {7, 2, 2, 2, 2}, {5, 5, 5, 5, 7}, {5, 5, 5, 5, 2}, {5, 5, 7, 7, 5}, {5, 5, 2, 5, 5},
    {5, 5, 2, 2, 2}, {7, 1, 2, 4, 7},
};

/* The glyph of one character: digits, letters, and - . | / = ( ) ; anything
 * else (a space, '_') is blank. */
static const uint8_t *glyph_of(char ch)
{
    static const uint8_t blank[5] = {0}, minus[5] = {0, 0, 7, 0, 0}, dot[5] = {0, 0, 0, 0, 2},
                         bar[5] = {2, 2, 2, 2, 2}, slash[5] = {1, 1, 2, 4, 4}, equals[5] = {0, 7, 0, 7, 0},
                         open[5] = {1, 2, 2, 2, 1}, close[5] = {4, 2, 2, 2, 4};
    if (ch >= '0' && ch <= '9')
        return DIGITS[ch - '0'];
    if (ch >= 'A' && ch <= 'Z')
        return LETTERS[ch - 'A'];
    if (ch >= 'a' && ch <= 'z')
        return LETTERS[ch - 'a'];
    switch (ch) {
    case '-': return minus;
    case '.': return dot;
    case '|': return bar;
    case '/': return slash;
    case '=': return equals;
    case '(': return open;
    case ')': return close;
    default: return blank;
    }
}

/* Text in the 3x5 font at (x, y), s pixels per font pixel, each glyph 4
 * font pixels wide (glyph_of). */
static void draw_text(const canvas *cv, int x, int y, int s, const char *text, const uint8_t ink[3])
{
    for (int g = 0; text[g]; g++) {
        const uint8_t *glyph = glyph_of(text[g]);
        for (int row = 0; row < 5; row++)
            for (int col = 0; col < 3; col++)
                if (glyph[row] >> (2 - col) & 1)
                    fill_rect(cv, x + (4 * g + col) * s, y + row * s, s, s, ink);
    }
}

const char *sr_output_legend(sr_output o)
{
    switch (o) {
    case SR_OUTPUT_ORDER: return "order";
    case SR_OUTPUT_STEPS: return "log10 steps";
    case SR_OUTPUT_HAMILTONIAN: return "log10 |H|";
    case SR_OUTPUT_ERROR: return "log10 error (rad)";
    case SR_OUTPUT_STATUS: return "why rays ended";
    case SR_OUTPUT_REDSHIFT: return "redshift g";
    case SR_OUTPUT_IMAGE: break;
    }
    return NULL;
}

/* Pixels per font pixel of a legend: H / 72 in [1, 4], smaller while the
 * legend (width font pixels, and its title unless that does not fit at 1)
 * is wider than the image. *title_w: the title's font pixels, 0 if dropped. */
static int legend_scale(const canvas *cv, int width, const char *title, int *title_w)
{
    int s = cv->H / 72 < 1 ? 1 : cv->H / 72 > 4 ? 4 : cv->H / 72;
    int t = title ? 4 * (int)strlen(title) + 2 : 0;
    if ((width + t + 3) > cv->W)
        t = 0; /* no room for words even at one pixel a font pixel */
    while (s > 1 && (width + t + 3) * s > cv->W)
        s--;
    *title_w = t;
    return s;
}

/* The legend's strip (box_h high from y, font pixels w wide from x0 plus
 * the title's t before it) with the title written at its start. Returns
 * the x where the legend's own cells begin. */
static int draw_strip(const canvas *cv, int x0, int y, int s, int w, const char *title, int t, const uint8_t strip[3],
                      const uint8_t ink[3])
{
    fill_rect(cv, x0 - s, y - s, (w + t) * s + 2 * s, 9 * s + 2 * s, strip);
    if (t > 0)
        draw_text(cv, x0 + s, y + 2 * s, s, title, ink);
    return x0 + t * s;
}

/* Black or white ink, whichever reads on c. */
static const uint8_t *ink_on(const uint8_t c[3])
{
    static const uint8_t black[3] = {0, 0, 0}, white[3] = {255, 255, 255};
    return 0.2126 * c[0] + 0.7152 * c[1] + 0.0722 * c[2] > 140 ? black : white;
}

/* A legend entry: a colour and its words (or digits). */
typedef struct {
    uint8_t c[3];
    char text[24];
} swatch;

/* The swatches left to right from the bottom-left corner after the title,
 * each in its colour with its text written on it, on a strip of colour strip. */
static void draw_swatches(const canvas *cv, const swatch *sw, int n, const uint8_t strip[3], const char *title)
{
    int width = 0;
    for (int k = 0; k < n; k++)
        width += 4 * (int)strlen(sw[k].text) + 4;
    int t;
    const int s = legend_scale(cv, width, title, &t);
    const int y = cv->H - 9 * s - 2 * s;
    if (n == 0 || y < s)
        return;
    int x = draw_strip(cv, 2 * s, y, s, width - 1, title, t, strip, ink_on(strip));
    for (int k = 0; k < n; k++) {
        const int box_w = (4 * (int)strlen(sw[k].text) + 3) * s;
        fill_rect(cv, x, y, box_w, 9 * s, sw[k].c);
        draw_text(cv, x + 2 * s, y + 2 * s, s, sw[k].text, ink_on(sw[k].c));
        x += box_w + s;
    }
}

/* One swatch per order present, with its number, on a black strip. */
static void draw_legend(const canvas *cv, uint64_t present)
{
    const uint8_t black[3] = {0, 0, 0};
    swatch sw[64];
    int n = 0;
    for (int k = 0; k < 64; k++)
        if (present >> k & 1) {
            sr_order_colour(k, sw[n].c);
            snprintf(sw[n].text, sizeof sw[n].text, "%d", k);
            n++;
        }
    draw_swatches(cv, sw, n, black, sr_output_legend(SR_OUTPUT_ORDER));
}

/* A legend bar after its title: n bands side by side in cells cell font
 * pixels wide, coloured by colour(k), every per-th labelled by label(k). */
static void draw_bar(const canvas *cv, sr_output o, int n, int cell, int per, void (*colour)(int k, int n, uint8_t c[3]),
                     void (*label)(int k, int per, const void *ctx, char *text, size_t cap), const void *ctx)
{
    const uint8_t black[3] = {0, 0, 0};
    int t;
    const char *title = sr_output_legend(o);
    const int s = legend_scale(cv, n * cell, title, &t);
    const int y = cv->H - 9 * s - 2 * s;
    if (y < s)
        return;
    const int x0 = draw_strip(cv, 2 * s, y, s, n * cell, title, t, black, ink_on(black));
    for (int k = 0; k < n; k++) {
        uint8_t c[3];
        colour(k, n, c);
        fill_rect(cv, x0 + k * cell * s, y, cell * s, 9 * s, c);
    }
    for (int k = 0; k < n; k += per) {
        char text[16];
        uint8_t c[3];
        label(k, per, ctx, text, sizeof text);
        colour(k, n, c);
        draw_text(cv, x0 + k * cell * s + s, y + 2 * s, s, text, ink_on(c));
    }
}

static void diag_label(int k, int per, const void *ctx, char *text, size_t cap)
{
    snprintf(text, cap, "%d", *(const int *)ctx + k / per); /* log10 of the decade's lower edge */
}

/* A log scale's legend bar: the bands side by side in equal cells, each
 * decade's first cell labelled with log10 of its lower edge (the label runs
 * over the decade's cells), on a black strip. */
static void draw_scale_legend(const canvas *cv, sr_output o)
{
    const diag_scale sc = scale_of(o);
    const int e0 = (int)lround(log10(sc.lo));
    const int cell = (13 + sc.m - 1) / sc.m; /* font pixels per cell: a decade holds "-16" */
    draw_bar(cv, o, sc.n, cell, sc.m, sr_diag_band_colour, diag_label, &e0);
}

static void redshift_band_colour(int k, int n, uint8_t c[3])
{
    (void)n;
    redshift_colour(k, c);
}

static void redshift_label(int k, int per, const void *ctx, char *text, size_t cap)
{
    (void)ctx;
    snprintf(text, cap, "%g", REDSHIFT_LO * ldexp(1.0, k / per));
}

/* Output redshift's legend bar: its bands side by side, each octave's first
 * cell labelled with its lower edge (0.25, 0.5, 1), on a black strip. */
static void draw_redshift_legend(const canvas *cv)
{
    draw_bar(cv, SR_OUTPUT_REDSHIFT, REDSHIFT_BANDS, 5, REDSHIFT_PER_OCTAVE, redshift_band_colour, redshift_label,
             NULL); /* 5 font pixels a band: an octave holds "0.25" */
}

/* Output status's legend: a swatch per reason present, named on it (its
 * code where the names do not fit the image's width). */
static void draw_status_legend(const canvas *cv, uint64_t present)
{
    const uint8_t strip[3] = {160, 160, 160};
    swatch sw[REASONS];
    int n = 0, width = 0;
    for (int k = 0; k < REASONS; k++)
        if (present >> k & 1) {
            sr_status_colour((sr_ray_reason)k, sw[n].c);
            snprintf(sw[n].text, sizeof sw[n].text, "%s", sr_ray_reason_name((sr_ray_reason)k)); /* '_' draws blank */
            width += 4 * (int)strlen(sw[n].text) + 4;
            n++;
        }
    if (width + 3 > cv->W)
        for (int k = 0, j = 0; k < REASONS; k++)
            if (present >> k & 1)
                snprintf(sw[j++].text, sizeof sw[0].text, "%d", k);
    draw_swatches(cv, sw, n, strip, sr_output_legend(SR_OUTPUT_STATUS));
}

/* ------------------------------------------------------------ the loop */

/* What a row's samples came to; rows are summed in integers, so the totals
 * are the same for any thread count. */
typedef struct {
    long rays, steps, escaped, captured, failed, undecided, max_steps;
    uint64_t orders; /* bit k: some sample has order k (63: 63 or more); output order only */
    uint64_t reasons; /* bit k: some pixel shows reason k; output status only */
    double worst;     /* the largest error estimate of the samples (-1: none yet) */
} tally;

/* A sample's error estimate into the row's worst (NaN: nothing to count). */
static void note_estimate(tally *t, double estimate)
{
    if (estimate > t->worst)
        t->worst = estimate;
}

/* The fates of m samples into the tally (and, for output order, the orders
 * the legend lists), tallied by kind first. */
static void count(const render_ctx *c, tally *t, int m, const sr_ray_status *fate, const double *swept)
{
    long by_fate[SR_RAY_UNDECIDED + 1] = {0};
    for (int k = 0; k < m; k++)
        by_fate[fate[k] <= SR_RAY_UNDECIDED ? fate[k] : SR_RAY_FAILED]++;
    t->escaped += by_fate[SR_RAY_ESCAPED];
    t->captured += by_fate[SR_RAY_CAPTURED];
    t->failed += by_fate[SR_RAY_FAILED];
    t->undecided += by_fate[SR_RAY_UNDECIDED];
    t->max_steps += by_fate[SR_RAY_MAX_STEPS];
    if (c->scene->output == SR_OUTPUT_ORDER) /* for the legend */
        for (int k = 0; k < m; k++)
            if (fate[k] == SR_RAY_ESCAPED) {
                int order = order_of(swept[k]);
                t->orders |= (uint64_t)1 << (order < 63 ? order : 63);
            }
}

/* The pixel from the sum of its n x n samples' colours. When n x n is a
 * power of two (n = 1, 2, 4) its reciprocal is exact, so multiplying gives
 * the quotient's very bits without the divides (they were a sizeable share
 * of the 1080p pass). */
static inline void put_pixel(uint8_t *px, const double acc[3], int n)
{
    const int nn = n * n;
    if ((nn & (nn - 1)) == 0) {
        const double inv = 1.0 / nn;
        for (int k = 0; k < 3; k++)
            px[k] = to_byte(acc[k] * inv);
        return;
    }
    for (int k = 0; k < 3; k++)
        px[k] = to_byte(acc[k] / nn);
}

/* Mode direct: row j, one traced ray per sample. */
static void row_direct(const render_ctx *c, const double (*base)[3], uint8_t *row, tally *t)
{
    const int W = c->cw, n = c->scene->camera.samples;
    sr_ray_setup su = c->setup;
    for (int i = 0; i < W && !cancel_raised(c); i++) {
        double acc[3] = {0, 0, 0};
        for (int a = 0; a < n; a++)
            for (int b = 0; b < n; b++) {
                double d_cam[3];
                sample_direction(&c->cam, base[a], c->x0 + i + (b + 0.5) / n, d_cam);
                const double D = traced_direction(c, d_cam, su.direction);
                sr_ray_result res;
                sr_trace_ray(&c->scene->integrator, &su, &res, NULL, NULL, NULL);
                note_estimate(t, res.error_estimate);
                float rgb[3];
                sr_sky_footprint fps;
                const sr_sky_footprint *fp = traced_footprint(c, d_cam, su.direction, &res, &fps);
                if (c->disk)
                    shade_with_disk(c, su.direction, &res, D, fp, NULL, rgb);
                else
                    shade(c, res.status, res.sky, res.swept, D, fp, rgb);
                for (int k = 0; k < 3; k++)
                    acc[k] += rgb[k];
                count(c, t, 1, &res.status, &res.swept);
                t->rays++;
                t->steps += res.steps;
            }
        put_pixel(row + 3 * i, acc, n);
    }
}

/* Diagnostic outputs (mode direct): row j, one traced ray per sample; the
 * pixel shows the max (or the worst) over its samples, never a blend. */
static void row_diag(const render_ctx *c, const double (*base)[3], uint8_t *row, tally *t)
{
    const int W = c->cw, n = c->scene->camera.samples;
    const sr_output o = c->scene->output;
    const diag_scale sc = scale_of(o);
    sr_ray_setup su = c->setup;
    for (int i = 0; i < W && !cancel_raised(c); i++) {
        double vmax = -1;                     /* largest finite value over the counted samples */
        int counted = 0, bad = 0, grey = 0;   /* samples outside the shadow; non-finite values; error: no comparison */
        int worst = -1;
        sr_ray_reason worst_reason = SR_REASON_NONE;
        for (int a = 0; a < n; a++)
            for (int b = 0; b < n; b++) {
                double d_cam[3];
                sample_direction(&c->cam, base[a], c->x0 + i + (b + 0.5) / n, d_cam);
                traced_direction(c, d_cam, su.direction);
                sr_ray_result res;
                sr_trace_ray(&c->scene->integrator, &su, &res, NULL, NULL, NULL);
                note_estimate(t, res.error_estimate);
                count(c, t, 1, &res.status, &res.swept);
                t->rays++;
                t->steps += res.steps;
                if (o == SR_OUTPUT_STATUS) {
                    int sev = severity(res.status, res.reason);
                    if (sev > worst) {
                        worst = sev;
                        worst_reason = res.reason;
                    }
                    continue;
                }
                if (res.status == SR_RAY_CAPTURED || res.status == SR_RAY_UNDECIDED)
                    continue; /* the shadow */
                counted++;
                double v;
                if (o == SR_OUTPUT_ERROR) {
                    if (res.status != SR_RAY_ESCAPED) {
                        grey = 1;
                        continue;
                    }
                    v = res.error_estimate; /* against exact: pi where exact captures, NaN undecided */
                    if (isnan(v)) {
                        grey = 1;
                        continue;
                    }
                } else {
                    v = o == SR_OUTPUT_STEPS ? (double)res.steps : res.h_max;
                }
                if (!isfinite(v))
                    bad = 1;
                else if (v > vmax)
                    vmax = v;
            }
        uint8_t *px = row + 3 * i;
        if (o == SR_OUTPUT_STATUS) {
            sr_status_colour(worst_reason, px);
            t->reasons |= (uint64_t)1 << ((int)worst_reason < REASONS ? (int)worst_reason : 0);
        } else if (counted == 0) {
            px[0] = px[1] = px[2] = 0;
        } else if (grey) {
            memcpy(px, DIAG_GREY, 3);
        } else if (bad) {
            memcpy(px, DIAG_MAGENTA, 3);
        } else {
            sr_diag_band_colour(diag_band(vmax < 0 ? 0 : vmax, &sc), sc.n, px);
        }
    }
}

/* Steps (pixel i, sub-row a, sub-column b) to the next of a row's samples. */
static void next_sample(int n, int *i, int *a, int *b)
{
    if (++*b < n)
        return;
    *b = 0;
    if (++*a < n)
        return;
    *a = 0;
    ++*i;
}

/* A table sample with a disk: its crossings from the table (n of them, in
 * x), or, where the table cannot answer them (n < 0), the ray traced
 * (counted in the tally). glow: shade_with_disk's, for n >= 0 only. */
static void shade_table_disk(const render_ctx *c, const double d[3], double doppler, sr_ray_status fate,
                             const double sky[3], double swept, int n, const sr_crossing *x, double b, tally *t,
                             const sr_sky_footprint *fp, const float *glow, float rgb[3])
{
    sr_ray_result res;
    if (n < 0) {
        sr_ray_setup su = c->setup;
        memcpy(su.direction, d, sizeof su.direction);
        sr_trace_ray(&c->scene->integrator, &su, &res, NULL, NULL, NULL);
        note_estimate(t, res.error_estimate);
        t->rays++;
        t->steps += res.steps;
    } else {
        res.status = fate;
        res.swept = swept;
        memcpy(res.sky, sky, sizeof res.sky);
        res.n_crossings = n;
        res.b = b;
        memcpy(res.crossing, x, (size_t)n * sizeof *x);
    }
    shade_with_disk(c, d, &res, doppler, fp, glow, rgb);
}

/* Mode table: row j's samples (pixel by pixel, n x n each) in batches through
 * the table, whose lookups run faster side by side (sr_table_sample_batch). */
static void row_table(const render_ctx *c, const double (*base)[3], uint8_t *row, tally *t)
{
    const int W = c->cw, n = c->scene->camera.samples;
    const long total = (long)W * n * n;
    int gi = 0, ga = 0, gb = 0; /* the next sample to generate: pixel i, sub-row a, sub-column b */
    int si = 0, sa = 0, sb = 0; /* the next sample to shade */
    const double step = 1.0 / n;
    double acc[3] = {0, 0, 0};
    for (long q0 = 0; q0 < total; q0 += SR_TABLE_BATCH) {
        int m = total - q0 < SR_TABLE_BATCH ? (int)(total - q0) : SR_TABLE_BATCH;
        double d[SR_TABLE_BATCH][3], sky[SR_TABLE_BATCH][3], swept[SR_TABLE_BATCH], D[SR_TABLE_BATCH];
        double d_cam[SR_TABLE_BATCH][3], stretch[SR_TABLE_BATCH][2]; /* line skies only */
        sr_ray_status fate[SR_TABLE_BATCH];
        sr_table_disk_batch disk;
        const double *rows[SR_TABLE_BATCH];
        double xs[SR_TABLE_BATCH];
        if (n == 1) { /* the general form's x, (x0 + i) + 0.5, without the stepping */
            for (int k = 0; k < m; k++) {
                rows[k] = base[0];
                xs[k] = c->x0 + (int)(q0 + k) + 0.5;
            }
        } else {
            for (int k = 0; k < m; k++) {
                rows[k] = base[ga];
                xs[k] = c->x0 + gi + (gb + 0.5) * step;
                next_sample(n, &gi, &ga, &gb);
            }
        }
        sample_directions(&c->cam, m, rows, xs, d);
        if (c->lines)
            memcpy(d_cam, d, (size_t)m * sizeof d[0]);
        for (int k = 0; k < m; k++)
            D[k] = 1.0;
        if (c->cam.moving) /* the table's way: aberration per sample */
            for (int k = 0; k < m; k++) {
                double dc[3] = {d[k][0], d[k][1], d[k][2]};
                D[k] = sr_aberrate(c->cam.velocity, dc, d[k]);
            }
        double (*st)[2] = c->lines ? stretch : NULL;
        if (c->table && c->disk) {
            sr_table_sample_batch_disk(c->table, c->e1, m, (const double (*)[3])d, sky, swept, fate, &t->worst,
                                       &disk, st);
        } else if (c->table) {
            sr_table_sample_batch(c->table, c->e1, m, (const double (*)[3])d, sky, swept, fate, &t->worst, st);
        } else { /* the whole frame is shadow */
            for (int k = 0; k < m; k++)
                fate[k] = SR_RAY_CAPTURED;
        }
        float rgb[SR_TABLE_BATCH][3];
        if (!c->disk && !st) { /* the common frame: no disk, no lines */
            shade_batch(c, m, fate, (const double (*)[3])sky, swept, D, rgb);
        } else {
            /* a disk's escaped samples the table answers: their glow read as one batch */
            float glow[SR_TABLE_BATCH][3];
            unsigned char read[SR_TABLE_BATCH] = {0};
            const int batch_glow = c->disk && !st && sky_is_glow(c);
            if (batch_glow) {
                for (int k = 0; k < m; k++)
                    read[k] = fate[k] == SR_RAY_ESCAPED && disk.n[k] >= 0;
                sr_sky_sample_diffuse_batch(c->sky, m, (const double (*)[3])sky, read, glow);
            }
            for (int k = 0; k < m; k++) {
                sr_sky_footprint fps;
                const sr_sky_footprint *fp = NULL;
                if (st && fate[k] == SR_RAY_ESCAPED) {
                    footprint_of(c, d_cam[k], d[k], sky[k], st[k], &fps);
                    fp = &fps;
                }
                if (c->disk)
                    shade_table_disk(c, d[k], D[k], fate[k], sky[k], swept[k], disk.n[k], disk.crossing[k],
                                     disk.b[k], t, fp, read[k] ? glow[k] : NULL, rgb[k]);
                else
                    shade(c, fate[k], sky[k], swept[k], D[k], fp, rgb[k]);
            }
        }
        count(c, t, m, fate, swept);
        if (n == 1) { /* a sample a pixel: put_pixel's sum of one and quotient by 1 are exact, left out */
            uint8_t *px = row + 3 * q0;
            for (int k = 0; k < m; k++)
                for (int ch = 0; ch < 3; ch++)
                    px[3 * k + ch] = to_byte(rgb[k][ch]);
            continue;
        }
        /* summed in a loop of their own: a colour read back right after the
         * shading's three 4-byte stores would stall on store forwarding */
        for (int k = 0; k < m; k++) {
            for (int ch = 0; ch < 3; ch++)
                acc[ch] += rgb[k][ch];
            if (sa == n - 1 && sb == n - 1) { /* the pixel's last sample */
                put_pixel(row + 3 * si, acc, n);
                acc[0] = acc[1] = acc[2] = 0;
            }
            next_sample(n, &si, &sa, &sb);
        }
    }
}

void sr_render_stats_add(sr_render_stats *sum, const sr_render_stats *s)
{
    sum->rays += s->rays;
    sum->steps += s->steps;
    sum->escaped += s->escaped;
    sum->captured += s->captured;
    sum->failed += s->failed;
    sum->undecided += s->undecided;
    sum->max_steps += s->max_steps;
    sum->samples += s->samples;
    sum->orders |= s->orders;
    sum->reasons |= s->reasons;
    if (s->error_estimate > sum->error_estimate || (isnan(sum->error_estimate) && !isnan(s->error_estimate)))
        sum->error_estimate = s->error_estimate; /* the worst piece's */
    sum->mode = s->mode;
    sum->mode_reason = s->mode_reason;
    if (s->table_nodes) { /* the first piece built or found the table */
        sum->table_error = s->table_error;
        sum->disk_error = s->disk_error;
        sum->table_nodes = s->table_nodes;
        sum->table_cached |= s->table_cached;
    }
}

void sr_render_legend(const sr_scene *scene, uint64_t orders, uint64_t reasons, uint8_t *rgb8)
{
    canvas w = {rgb8, scene->camera.width, scene->camera.height, 0, 0, 0, 0};
    sr_scene_window(scene, &w.ox, &w.oy, &w.cw, &w.ch);
    if (scene->output == SR_OUTPUT_ORDER)
        draw_legend(&w, orders);
    else if (scene->output == SR_OUTPUT_STATUS)
        draw_status_legend(&w, reasons);
    else if (sr_output_is_diagnostic(scene->output))
        draw_scale_legend(&w, scene->output);
    else if (scene->output == SR_OUTPUT_REDSHIFT)
        draw_redshift_legend(&w);
}

sr_status sr_render(const sr_scene *scene, const sr_sky *sky, uint8_t *rgb8, const sr_render_control *ctl,
                    sr_render_stats *stats, sr_error *err)
{
    sr_status st = sr_scene_validate(scene, err);
    if (st != SR_OK)
        return st;
    render_ctx c = {.scene = scene, .sky = sky, .cancel = ctl ? ctl->cancel : NULL};
    if ((st = sr_camera_from_scene(scene, &c.cam, err)) != SR_OK)
        return st;
    const int n = scene->camera.samples;
    sr_scene_window(scene, &c.x0, &c.y0, &c.cw, &c.ch);
    const int W = c.cw, Hh = c.ch; /* the pixels drawn */
    sr_ray_setup_from_scene(scene, &c.cam, &c.setup);
    for (int k = 0; k < 3; k++)
        c.e1[k] = c.cam.position[k] / scene->observer.r;
    c.disk = scene->disk.kind != SR_DISK_NONE;
    const int emits = scene->sky.kind == SR_SKY_STARS || scene->sky.kind == SR_SKY_BSC;
    c.sky_gain = emits && scene->output == SR_OUTPUT_IMAGE ? (float)exp2(scene->camera.exposure) : 1.0f;
    if (c.cam.moving)
        sr_observer_frame_from_scene(scene, &c.frame);
    c.uniform_sky = scene->sky.kind == SR_SKY_UNIFORM;
    if (c.uniform_sky) { /* exposure 0: the sky seen unshifted has Y = 1 */
        c.colours = sr_colour_table_get();
        c.sky_scale = exp2(scene->camera.exposure) / sr_colour_luminance(c.colours, scene->sky.temperature);
    }
    if (c.disk)
        sr_disk_shading_init(scene, &c.shading);
    const char *mode_reason = NULL;
    c.mode = sr_scene_effective_mode(scene, &mode_reason);
    int threads = ctl && ctl->threads > 0 ? ctl->threads : omp_get_max_threads();

    /* Mode table: one table for the observer (cached across renders), unless
     * the whole frame is shadow, which needs nothing traced at all. */
    int built = 0;
    sr_table_cache *cache = ctl ? ctl->tables : NULL;
    sr_table_info info = {0};
    if (c.mode == SR_MODE_TABLE && (c.disk || frame_leaves_shadow(&c))) { /* a disk may lie in front of the shadow */
        sr_table_spec spec;
        sr_table_spec_from_scene(scene, &spec);
        if ((st = sr_table_acquire(cache, &spec, threads, &c.table, &built, err)) != SR_OK)
            return st;
        sr_table_get_info(c.table, &info);
    }

    /* Point stars: found in the observer's table (mode direct: a table of
     * `exact`'s rays, as a point has no pixel of its own to trace); a line
     * sky's footprints read the same table's stretch. */
    const sr_table *sky_table = c.table;
    sr_table_spec sky_spec;
    c.point_stars = scene->output == SR_OUTPUT_IMAGE && sr_sky_star_count(sky) > 0;
    c.lines = scene->output == SR_OUTPUT_IMAGE && !c.uniform_sky && sr_sky_draws_lines(sky);
    c.pixel_span = 2.0 * c.cam.tan_half_fov / c.cam.width;
    if ((c.point_stars || c.lines) && c.mode == SR_MODE_DIRECT) {
        sr_table_spec_from_scene(scene, &sky_spec);
        sky_spec.integrator.method = sr_method_find("exact");
        sky_spec.integrator.frame = SR_FRAME_PLANAR;
        if ((st = sr_table_acquire(cache, &sky_spec, threads, &sky_table, NULL, err)) != SR_OK) {
            sr_table_release(cache, c.table);
            return st;
        }
    }
    c.line_table = sky_table;
    if (c.point_stars && (st = stars_prepare(scene, sky, &c.cam, sky_table, threads, &c.stars, err)) != SR_OK) {
        if (sky_table != c.table)
            sr_table_release(cache, sky_table);
        sr_table_release(cache, c.table);
        return st;
    }
    const sr_colour_table *star_colours = sr_colour_table_get();

    long rays = 0, steps = 0, esc = 0, cap = 0, fail = 0, und = 0, maxs = 0;
    uint64_t orders = 0, reasons = 0;
    double worst = -1;
    const int diag = sr_output_is_diagnostic(scene->output); /* mode direct: sr_scene_effective_mode */
    int rows_done = 0, cancelled = 0;

#pragma omp parallel for schedule(dynamic, 1) num_threads(threads) \
    reduction(+ : rays, steps, esc, cap, fail, und, maxs) reduction(| : orders, reasons) reduction(max : worst)
    for (int j = 0; j < Hh; j++) {
        int stop;
#pragma omp atomic read
        stop = cancelled;
        if (stop || (ctl && ctl->cancel && *ctl->cancel))
            continue;
        double base[SR_MAX_SAMPLES][3]; /* n <= SR_MAX_SAMPLES: sr_scene_validate */
        for (int a = 0; a < n; a++)
            row_base(&c.cam, c.y0 + j + (a + 0.5) / n, base[a]);
        tally t = {.worst = -1};
        uint8_t *row = rgb8 + 3 * (size_t)j * W;
        if (diag)
            row_diag(&c, (const double (*)[3])base, row, &t);
        else if (c.mode == SR_MODE_TABLE)
            row_table(&c, (const double (*)[3])base, row, &t);
        else
            row_direct(&c, (const double (*)[3])base, row, &t);
        if (c.point_stars)
            stars_paint_row(&c.stars, star_colours, j, row);
        rays += t.rays;
        steps += t.steps;
        esc += t.escaped;
        cap += t.captured;
        fail += t.failed;
        und += t.undecided;
        maxs += t.max_steps;
        orders |= t.orders;
        reasons |= t.reasons;
        worst = t.worst > worst ? t.worst : worst;
        int done;
#pragma omp atomic capture
        done = ++rows_done;
        if (ctl && ctl->progress && omp_get_thread_num() == 0)
            if (ctl->progress(ctl->ctx, (double)done / Hh)) {
#pragma omp atomic write
                cancelled = 1;
            }
    }
    if (!(ctl && ctl->skip_legend))
        sr_render_legend(scene, orders, reasons, rgb8);
    if (c.table && built) { /* the rays this render traced are the table's */
        rays += info.rays;
        steps += info.steps;
    }
    if (stats) {
        stats->rays = rays;
        stats->steps = steps;
        stats->escaped = esc;
        stats->captured = cap;
        stats->failed = fail;
        stats->undecided = und;
        stats->max_steps = maxs;
        stats->samples = (long)W * Hh * n * n;
        stats->mode = c.mode;
        stats->mode_reason = mode_reason;
        stats->table_error = c.mode != SR_MODE_TABLE ? NAN : c.table ? info.error : 0.0;
        stats->disk_error = c.mode != SR_MODE_TABLE || !c.disk ? NAN : c.table ? info.disk_error : 0.0;
        stats->table_nodes = c.table ? info.nodes : 0;
        stats->table_cached = c.table != NULL && !built;
        stats->orders = orders;
        stats->reasons = reasons;
        stats->error_estimate = worst >= 0 ? worst : NAN;
    }
    if (c.point_stars)
        stars_free(&c.stars);
    if (sky_table != c.table)
        sr_table_release(cache, sky_table);
    sr_table_release(cache, c.table);
    if (cancelled || (ctl && ctl->cancel && *ctl->cancel))
        return sr_fail(err, SR_ERR_CANCELLED, "", "the render was cancelled");
    if (ctl && ctl->progress)
        ctl->progress(ctl->ctx, 1.0);
    return SR_OK;
}
