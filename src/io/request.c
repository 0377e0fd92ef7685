/* request.c — the shared request path: scene -> sky, scene -> PNG bytes,
 * scene + pixel -> trace JSON. The CLI and the server both call these, so
 * they cannot disagree. Uses only symray.h and symray_io.h; never prints,
 * exits or touches anything but the files a scene names.
 */
#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "symray_io.h"

/* Limits on a stored sky image, checked before decoding. */
#define SKY_IMAGE_MAX_SIDE 16384
#define SKY_IMAGE_MAX_PIXELS (64L * 1024 * 1024)

/* Trace requests record at most this many states (64 bytes each). */
#define TRACE_MAX_STATES 1000000

/* ------------------------------------------------------------------ skies */

static sr_status sky_from_image(const sr_scene *scene, const char *sky_dir, sr_sky **sky,
                                sr_error *err)
{
    const char *name = scene->sky.image;
    if (!sky_dir || sky_dir[0] == '\0')
        return sr_fail_rule(err, SR_ERR_RULE, "sky.image", "sky.kind image needs a sky directory, and none is configured",
                            "%s", "");
    if (name[0] == '\0')
        return sr_fail_rule(err, SR_ERR_RULE, "sky.image", "sky.kind image needs sky.image, the name of a stored sky",
                            "%s", "");
    if (!memchr(name, '\0', sizeof scene->sky.image) || !sr_sky_name_valid(name)) /* the scene's own rule */
        return sr_fail_rule(err, SR_ERR_RULE, "sky.image",
                            "sky.image must match ^[A-Za-z0-9][A-Za-z0-9_.-]{0,62}$ and contain no \"..\"", "%s", "");

    char path[PATH_MAX];
    int n = snprintf(path, sizeof path, "%s/%s.png", sky_dir, name);
    if (n < 0 || (size_t)n >= sizeof path)
        return sr_fail(err, SR_ERR_LIMIT, "sky.image", "the sky image path is too long");

    struct stat info;
    if (stat(path, &info) != 0 && errno == ENOENT)
        return sr_fail(err, SR_ERR_NOT_FOUND, "sky.image", "no stored sky named '%s' (%s.png in %s)", name, name,
                       sky_dir);

    float *rgb = NULL;
    int w = 0, h = 0;
    sr_status st = sr_png_read_file(path, SKY_IMAGE_MAX_SIDE, SKY_IMAGE_MAX_PIXELS, &rgb, &w, &h, err);
    if (st != SR_OK) /* its errors name sky.image */
        return st;
    *sky = sr_sky_new_image(rgb, w, h);
    free(rgb);
    if (!*sky)
        return sr_fail(err, SR_ERR_MEMORY, "sky.image", "out of memory building the sky image");
    return SR_OK;
}

static sr_status sky_from_catalogue(sr_sky **sky, sr_error *err)
{
    sr_star *stars = NULL;
    size_t n = 0;
    sr_status st = sr_bsc_load(SR_BSC_DEFAULT_PATH, &stars, &n, err);
    if (st != SR_OK) /* its errors name sky.kind */
        return st;
    *sky = sr_sky_new_catalogue(stars, n);
    free(stars);
    if (!*sky)
        return sr_fail(err, SR_ERR_MEMORY, "sky.kind", "out of memory building the bsc sky");
    return SR_OK;
}

sr_status sr_sky_from_scene(const sr_scene *scene, const char *sky_dir, sr_sky **sky,
                            sr_error *err)
{
    *sky = NULL;
    switch (scene->sky.kind) {
    case SR_SKY_STARS:
        *sky = sr_sky_new_stars();
        break;
    case SR_SKY_FOUR_COLOR:
        *sky = sr_sky_new_four_color();
        break;
    case SR_SKY_GRID:
        *sky = sr_sky_new_grid();
        break;
    case SR_SKY_UNIFORM:
        *sky = sr_sky_new_uniform();
        break;
    case SR_SKY_BSC:
        return sky_from_catalogue(sky, err);
    case SR_SKY_IMAGE:
        return sky_from_image(scene, sky_dir, sky, err);
    default:
        return sr_fail(err, SR_ERR_TYPE, "sky.kind", "unknown sky.kind (%d)", (int)scene->sky.kind);
    }
    if (!*sky)
        return sr_fail(err, SR_ERR_MEMORY, "sky.kind", "out of memory building the sky");
    return SR_OK;
}

/* ----------------------------------------------------------------- render */

sr_status sr_scene_check_still(const sr_scene *scene, sr_error *err)
{
    if (sr_scene_is_still(scene))
        return SR_OK;
    const char *field = "animation.path";
    for (size_t i = 0; i < sr_param_count(); i++) {
        const sr_param *p = sr_param_at(i);
        if (sr_param_is_film(p) && !sr_param_is_default(p, scene)) {
            field = p->path;
            break;
        }
    }
    return sr_fail_rule(err, SR_ERR_RULE, field,
                        "animation fields describe a film: GET /v1/animation.webp, or symray animate; a still takes "
                        "none",
                        "%s", field);
}

sr_status sr_render_png(const sr_scene *scene, const sr_sky *sky, const sr_render_control *ctl,
                        sr_bytes *png, sr_render_stats *stats, sr_error *err)
{
    png->data = NULL;
    png->len = png->cap = 0;
    if (!sky)
        return sr_fail(err, SR_ERR_INTERNAL, "sky", "no sky to render against");
    sr_status st = sr_scene_validate(scene, err);
    if (st == SR_OK)
        st = sr_scene_check_still(scene, err);
    if (st != SR_OK)
        return st;

    int w, h; /* the crop's size, or the whole image's */
    sr_scene_window(scene, NULL, NULL, &w, &h);
    if (w <= 0 || h <= 0)
        return sr_fail(err, SR_ERR_INTERNAL, "camera.width", "the image must have at least one pixel");
    if ((size_t)w > SIZE_MAX / 3 / (size_t)h)
        return sr_fail(err, SR_ERR_LIMIT, "camera.width", "a %dx%d image is too large", w, h);
    uint8_t *rgb8 = malloc((size_t)w * (size_t)h * 3);
    if (!rgb8)
        return sr_fail(err, SR_ERR_MEMORY, "", "out of memory for a %dx%d image", w, h);

    st = sr_render(scene, sky, rgb8, ctl, stats, err);
    if (st != SR_OK) {
        free(rgb8);
        return st;
    }
    char *scene_json = sr_scene_to_json(scene);
    if (!scene_json) {
        free(rgb8);
        return sr_fail(err, SR_ERR_MEMORY, "", "out of memory writing the canonical scene");
    }
    sr_bytes encoded = {0};
    st = sr_png_encode_rgb8_threads(rgb8, w, h, scene_json, ctl ? ctl->threads : 0, &encoded, err);
    free(scene_json);
    free(rgb8);
    if (st != SR_OK) {
        free(encoded.data);
        return st;
    }
    *png = encoded;
    return SR_OK;
}

/* ------------------------------------------------------------------- films */

typedef struct {
    const sr_render_control *outer;
    int k, n;
} film_progress;

/* A frame's progress as the film's. */
static int frame_progress(void *ctx, double fraction)
{
    const film_progress *fp = ctx;
    return fp->outer->progress(fp->outer->ctx, (fp->k + fraction) / fp->n);
}

/* Tables a film keeps when its caller keeps none (one per eye: turn and
 * zoom need one, orbit one, infall one a frame and never the last again). */
#define FILM_TABLE_BYTES (16u << 20)

sr_status sr_render_film(const sr_scene *film, const sr_sky *sky, const sr_render_control *ctl,
                         sr_film_frame_fn frame, void *frame_ctx, sr_bytes *webp, sr_render_stats *stats,
                         sr_error *err)
{
    webp->data = NULL;
    webp->len = webp->cap = 0;
    sr_render_stats sum = {.table_error = NAN, .disk_error = NAN, .error_estimate = NAN};
    if (!sky)
        return sr_fail(err, SR_ERR_INTERNAL, "sky", "no sky to render against");
    sr_status st = sr_film_validate(film, err);
    if (st != SR_OK)
        return st;
    int w, h;
    sr_scene_window(film, NULL, NULL, &w, &h);
    uint8_t *rgb = malloc((size_t)w * (size_t)h * 3);
    sr_table_cache *own = NULL;
    sr_render_control c = ctl ? *ctl : (sr_render_control){0};
    if (!c.tables && !(c.tables = own = sr_table_cache_new(FILM_TABLE_BYTES)))
        st = sr_fail(err, SR_ERR_MEMORY, "", "out of memory");
    if (!rgb)
        st = sr_fail(err, SR_ERR_MEMORY, "", "out of memory for a %dx%d frame", w, h);
    sr_webp_film *enc = NULL;
    if (st == SR_OK)
        st = sr_webp_film_begin(w, h, film->animation.fps, film->animation.quality, film->animation.lossless, &enc,
                                err);
    film_progress fp = {ctl, 0, film->animation.frames};
    if (ctl && ctl->progress) {
        c.progress = frame_progress;
        c.ctx = &fp;
    }
    for (int k = 0; st == SR_OK && k < film->animation.frames; k++) {
        sr_scene still;
        sr_render_stats s = {0};
        fp.k = k;
        if ((st = sr_film_frame(film, k, &still, err)) != SR_OK || (st = sr_render(&still, sky, rgb, &c, &s, err)) != SR_OK)
            break;
        sr_render_stats_add(&sum, &s);
        if (frame && frame(frame_ctx, k, &still, rgb, w, h) != 0)
            st = sr_fail(err, SR_ERR_CANCELLED, "", "the film was stopped at frame %d", k);
        else
            st = sr_webp_film_add(enc, rgb, err);
    }
    if (st == SR_OK) {
        st = sr_webp_film_finish(enc, webp, err);
        enc = NULL;
    }
    sr_webp_film_abort(enc);
    sr_table_cache_free(own);
    free(rgb);
    if (stats)
        *stats = sum;
    return st;
}

/* ------------------------------------------------------------------ trace */

static int count_state(void *ctx, const sr_ray_state *st)
{
    (void)st;
    (*(long *)ctx)++;
    return 0;
}

/* Keeps the states whose index is round(k (total - 1) / (n - 1)),
 * k = 0 .. n - 1: n states evenly spread, both ends included (n = 1: the
 * last state). Indices count callbacks, so they need no step numbering. */
typedef struct {
    sr_ray_state *kept;
    long wanted; /* n, <= total */
    long total;  /* states the counting pass saw */
    long seen;   /* callbacks so far in this pass */
    long n_kept;
} state_sampler;

static long sampled_index(const state_sampler *sp, long k)
{
    if (sp->wanted == 1)
        return sp->total - 1;
    long long span = sp->total - 1, gaps = sp->wanted - 1;
    long long quotient = span / gaps, remainder = span % gaps;
    /* k * span / gaps rounded half up, without forming k * span */
    return (long)(k * quotient + (2 * k * remainder + gaps) / (2 * gaps));
}

static int sample_state(void *ctx, const sr_ray_state *st)
{
    state_sampler *sp = ctx;
    if (sp->n_kept < sp->wanted && sp->seen == sampled_index(sp, sp->n_kept))
        sp->kept[sp->n_kept++] = *st;
    sp->seen++;
    return 0;
}

/* The static-frame direction of mode->direction (the camera's frame) as
 * the render finds it in that mode: the aberration formula for a lookup,
 * the eye's own tetrad for a traced ray (observer.c); and its Doppler factor. */
static void eye_to_static(const sr_scene *scene, const sr_camera *cam, sr_mode how, sr_trace_mode *mode)
{
    mode->has_direction = 1;
    if (!cam->moving) {
        memcpy(mode->static_direction, mode->direction, sizeof mode->static_direction);
        mode->doppler = 1.0;
    } else if (how == SR_MODE_TABLE) {
        mode->doppler = sr_aberrate(cam->velocity, mode->direction, mode->static_direction);
    } else {
        sr_observer_frame frame;
        sr_observer_frame_from_scene(scene, &frame);
        mode->doppler = sr_observer_frame_direction(&frame, mode->direction, mode->static_direction);
    }
}

/* The disk's view of a traced ray (from setup's eye along its direction). */
static void disk_report(const sr_scene *scene, const sr_ray_setup *setup, const sr_ray_result *res, double doppler,
                        sr_disk_report *out)
{
    double e1[3], d[3], r0 = sqrt(setup->position[0] * setup->position[0] + setup->position[1] * setup->position[1] +
                                  setup->position[2] * setup->position[2]);
    double dn = sqrt(setup->direction[0] * setup->direction[0] + setup->direction[1] * setup->direction[1] +
                     setup->direction[2] * setup->direction[2]);
    for (int k = 0; k < 3; k++) {
        e1[k] = setup->position[k] / r0;
        d[k] = setup->direction[k] / dn;
    }
    sr_disk_report_ray(scene, e1, d, res, doppler, out);
}

sr_status sr_trace_direction_json(const sr_scene *scene, const double dir[3], char **json, sr_error *err)
{
    return sr_trace_direction_json_ctl(scene, dir, NULL, json, err);
}

sr_status sr_trace_direction_json_ctl(const sr_scene *scene, const double dir[3], sr_trace_control *ctl,
                                      char **json, sr_error *err)
{
    *json = NULL;
    sr_camera cam;
    sr_status st = sr_camera_from_scene(scene, &cam, err);
    if (st != SR_OK)
        return st;
    sr_ray_setup setup;
    sr_ray_setup_from_scene(scene, &cam, &setup);
    sr_trace_mode mode = {.mode = SR_MODE_DIRECT, .table_error = NAN, .disk_error = NAN};
    double dn = sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
    for (int k = 0; k < 3; k++)
        mode.direction[k] = dn > 0 && isfinite(dn) ? dir[k] / dn : dir[k]; /* the tracer names a bad one */
    eye_to_static(scene, &cam, SR_MODE_DIRECT, &mode);
    memcpy(setup.direction, mode.static_direction, sizeof setup.direction);
    setup.cancel = ctl ? ctl->cancel : NULL;
    sr_ray_result res;
    if ((st = sr_trace_ray(&scene->integrator, &setup, &res, NULL, NULL, err)) != SR_OK)
        return st;
    if (ctl)
        ctl->steps = res.steps;
    sr_disk_report disk;
    if (scene->disk.kind != SR_DISK_NONE) {
        disk_report(scene, &setup, &res, mode.doppler, &disk);
        mode.disk = &disk;
    }
    *json = sr_trace_to_json_mode(&scene->integrator, &res, NULL, 0, &mode);
    return *json ? SR_OK : sr_fail(err, SR_ERR_MEMORY, "", "out of memory writing the trace JSON");
}

/* Mode table: the pixel looked up in the observer's table; nothing traced.
 * Returns SR_OK with *json NULL when the table cannot answer the pixel's
 * disk crossings: the caller traces it. */
static sr_status table_pixel_json(const sr_scene *scene, sr_table_cache *tables, const sr_camera *cam,
                                  const double d_cam[3], char **json, sr_error *err)
{
    sr_ray_setup su, *setup = &su;
    sr_ray_setup_from_scene(scene, cam, &su);
    sr_trace_mode mode = {.mode = SR_MODE_TABLE};
    memcpy(mode.direction, d_cam, sizeof mode.direction);
    eye_to_static(scene, cam, SR_MODE_TABLE, &mode);
    memcpy(su.direction, mode.static_direction, sizeof su.direction);
    sr_table_spec spec;
    sr_table_spec_from_scene(scene, &spec);
    const sr_table *table = NULL;
    sr_status st = sr_table_acquire(tables, &spec, 0, &table, NULL, err);
    if (st != SR_OK)
        return st;
    sr_ray_result res;
    int answered = sr_table_ray(table, setup->position, setup->direction, &res) == 0;
    sr_table_info info;
    sr_table_get_info(table, &info);
    sr_table_release(tables, table);
    if (!answered)
        return SR_OK;
    mode.table_error = info.error;
    mode.table_nodes = info.nodes;
    mode.disk_error = info.disk_error;
    sr_disk_report disk;
    if (scene->disk.kind != SR_DISK_NONE) {
        disk_report(scene, setup, &res, mode.doppler, &disk);
        mode.disk = &disk;
    }
    *json = sr_trace_to_json_mode(&scene->integrator, &res, NULL, 0, &mode);
    return *json ? SR_OK : sr_fail(err, SR_ERR_MEMORY, "", "out of memory writing the trace JSON");
}

sr_status sr_trace_pixel_json(const sr_scene *scene, int i, int j, int max_states, char **json,
                              sr_error *err)
{
    sr_trace_control ctl = {.max_states = max_states};
    return sr_trace_pixel_json_ctl(scene, i, j, &ctl, json, err);
}

sr_status sr_trace_pixel_json_ctl(const sr_scene *scene, int i, int j, sr_trace_control *ctl, char **json,
                                  sr_error *err)
{
    *json = NULL;
    sr_trace_control none = {0};
    if (!ctl)
        ctl = &none;
    const int max_states = ctl->max_states;
    ctl->steps = 0;
    if (max_states < 0 || max_states > TRACE_MAX_STATES)
        return sr_fail_range(err, "states", 0, TRACE_MAX_STATES, 0, "", "%d", max_states);
    sr_status st = sr_scene_validate(scene, err);
    if (st != SR_OK)
        return st;
    sr_camera cam;
    st = sr_camera_from_scene(scene, &cam, err);
    if (st != SR_OK)
        return st;
    if (i < 0 || i >= cam.width || j < 0 || j >= cam.height)
        return sr_fail(err, SR_ERR_RULE, "pixel", "pixel (%d, %d) is outside the %dx%d image (0 <= i < %d, 0 <= j < %d)",
                       i, j, cam.width, cam.height, cam.width, cam.height);

    sr_ray_setup setup;
    sr_ray_setup_from_scene(scene, &cam, &setup);
    setup.cancel = ctl->cancel;
    sr_trace_mode mode = {.mode = SR_MODE_DIRECT, .table_error = NAN, .disk_error = NAN};
    sr_camera_direction(&cam, i + 0.5, j + 0.5, mode.direction);
    eye_to_static(scene, &cam, SR_MODE_DIRECT, &mode);
    memcpy(setup.direction, mode.static_direction, sizeof setup.direction);
    if (sr_scene_effective_mode(scene, &mode.mode_reason) == SR_MODE_TABLE) {
        if (max_states == 0) {
            st = table_pixel_json(scene, ctl->tables, &cam, mode.direction, json, err);
            if (st != SR_OK || *json)
                return st;
            mode.mode_reason = "the table does not cover this pixel's disk crossings: it was traced directly";
        } else {
            mode.mode_reason = "states need a traced ray: this pixel was traced directly";
        }
    }

    sr_ray_result res;
    state_sampler sampler = {0};
    if (max_states == 0) {
        st = sr_trace_ray(&scene->integrator, &setup, &res, NULL, NULL, err);
    } else {
        /* Two passes (the tracer is deterministic): count, then keep. */
        long total = 0;
        st = sr_trace_ray(&scene->integrator, &setup, &res, count_state, &total, err);
        if (st != SR_OK)
            return st;
        sampler.total = total;
        sampler.wanted = total < max_states ? total : max_states;
        if (sampler.wanted > 0) {
            sampler.kept = malloc((size_t)sampler.wanted * sizeof *sampler.kept);
            if (!sampler.kept)
                return sr_fail(err, SR_ERR_MEMORY, "states", "out of memory for %ld states",
                                    sampler.wanted);
            st = sr_trace_ray(&scene->integrator, &setup, &res, sample_state, &sampler, err);
        }
    }
    if (st == SR_OK)
        ctl->steps = res.steps;
    sr_disk_report disk;
    if (st == SR_OK && scene->disk.kind != SR_DISK_NONE) {
        disk_report(scene, &setup, &res, mode.doppler, &disk);
        mode.disk = &disk;
    }
    if (st == SR_OK) {
        *json = sr_trace_to_json_mode(&scene->integrator, &res, sampler.kept, (size_t)sampler.n_kept, &mode);
        if (!*json)
            st = sr_fail(err, SR_ERR_MEMORY, "", "out of memory writing the trace JSON");
    }
    free(sampler.kept);
    return st;
}
