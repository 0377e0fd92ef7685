/* symray_io.h — the format layer: scene JSON and `--set` text, PNG, the star
 * catalogue. Built on symray.h only (the lauxlib rule): everything here could
 * have been written by a user of the core library. Knows nothing of HTTP.
 */
#ifndef SYMRAY_IO_H
#define SYMRAY_IO_H

#include <stddef.h>
#include <stdint.h>

#include "symray.h"

/* ------------------------------------------------------ the parameter table
 * Every scene field is declared once (name, type, unit, range, default,
 * help); JSON parsing, `--set` / query parsing, validation messages, the
 * canonical form and the API docs all read this table. */

typedef enum {
    SR_PARAM_NUMBER,  /* double */
    SR_PARAM_INT,     /* int or long, see is_long */
    SR_PARAM_ENUM,    /* one of choices[] */
    SR_PARAM_BOOL,    /* true or false (an int, 0 or 1) */
    SR_PARAM_VEC3,    /* double[3] */
    SR_PARAM_STRING   /* char[] */
} sr_param_type;

typedef struct {
    const char *path;     /* dotted JSON path: "camera.fov" */
    sr_param_type type;
    const char *unit;     /* "deg", "rg-units", "" */
    double min, max;      /* inclusive ranges for numbers and ints */
    int min_exclusive;    /* 1: value must be > min */
    const char *const *choices; /* ENUM: NULL-terminated names */
    const char *const *labels;  /* ENUM: a person's name for each choice, parallel to choices
                                   ("Bright Star Catalogue" for bsc), or NULL: the names only */
    const char *help;
    int nullable;         /* JSON null allowed (sky.radius: infinity; camera.forward: toward the hole) */
    const char *pattern;  /* STRING: the ECMA-262 pattern a non-empty value matches (the core checks it), or NULL */
    const char *follows;  /* NUMBER: not given, the value follows this field's (integrator.tau follows rg,
                             sr_default_tau); given, it is the user's. NULL: a plain default. */
    const char *per_unit_from; /* with follows: the per-unit value is not one number but the chosen
                                  row's of this ENUM field (integrator.tau: integrator.method's
                                  SR_INTEGRATOR_TAU_KEY in GET /v1/integrators); NULL: one number */
} sr_param;

/* The key of a method's default step in units of rg (sr_method.tau_rg) in
 * the integrators JSON, which integrator.tau's per-unit value is read from. */
#define SR_INTEGRATOR_TAU_KEY "tau_rg"

size_t sr_param_count(void);
const sr_param *sr_param_at(size_t i);
const sr_param *sr_param_find(const char *path);
/* 1 if p is a film's field (animation.*): stills take their defaults only. */
int sr_param_is_film(const sr_param *p);

/* The choices of an ENUM row (0 for other rows; the integrator registry's
 * names for integrator.method); NULL past the end. */
size_t sr_param_choice_count(const sr_param *p);
const char *sr_param_choice_at(const sr_param *p, size_t i);
/* A person's name for choice i ("Deflection table" for mode table), or NULL
 * when the row names its choices only (the registry's methods). */
const char *sr_param_choice_label(const sr_param *p, size_t i);

/* The field as text that `--set` and a query read back to the same value
 * ("60", "0,0,1", "null", "inf", "yoshida6-grouped"). snprintf semantics. */
int sr_param_get_text(const sr_param *p, const sr_scene *s, char *buf, size_t n);
/* The same for the default (sr_scene_defaults), for help and the API docs. */
int sr_param_default_text(const sr_param *p, char *buf, size_t n);
/* "(0, 179.9]", "[1, 16384]"; for ENUM the choices "a, b, c"; for STRING
 * "at most 63 characters". snprintf semantics. */
int sr_param_range_text(const sr_param *p, char *buf, size_t n);

/* Does the field hold what the scene would hold had it never been given?
 * (A following field that was not given; else its text equals the
 * default's.) The canonical URL leaves such fields out. */
int sr_param_is_default(const sr_param *p, const sr_scene *s);
/* A following field's value (p->follows set) when the field it follows
 * holds x: integrator.tau at rg = x, say. NaN for other fields. */
double sr_param_follow_value(const sr_param *p, double x);

/* The field's value as a jansson JSON value (a new reference): unset and
 * non-finite values are null, -0 is written as 0. NULL on allocation
 * failure. (jansson's json_t; this header does not include jansson.h.) */
struct json_t;
struct json_t *sr_param_get_json(const sr_param *p, const sr_scene *s);

/* Parses a scene JSON document (strict: unknown fields, wrong types, NaN,
 * out-of-range values and duplicate keys are errors naming the field).
 * Fields not present keep the values already in *scene (call
 * sr_scene_defaults first). Runs sr_scene_validate at the end. */
sr_status sr_scene_from_json(const char *text, size_t len, sr_scene *scene, sr_error *err);
/* The same without the final sr_scene_validate, for callers that apply more
 * assignments (the CLI's --set) before validating. On error *scene is left
 * untouched (both functions). */
sr_status sr_scene_apply_json(const char *text, size_t len, sr_scene *scene, sr_error *err);

/* Applies one "dotted.path=value" assignment (the CLI's --set, and URL
 * query parameters): numbers, "inf", enum names, comma-separated vectors,
 * "null" where nullable. Does not run sr_scene_validate. */
sr_status sr_scene_set(sr_scene *scene, const char *path, const char *value, sr_error *err);

/* The canonical JSON of a scene: every field, sorted keys, compact,
 * %.17g numbers. malloc'd; NULL on allocation failure. */
char *sr_scene_to_json(const sr_scene *scene);

/* -------------------------------------------------------------------- PNG */

/* A growable byte buffer; free(buf.data) when done. */
typedef struct {
    uint8_t *data;
    size_t len, cap;
} sr_bytes;

/* Encodes 8-bit RGB rows (top first) into out, with tEXt chunks
 * "Software" = "symray <version>" and, if scene_json is not NULL,
 * "symray:scene" = scene_json. Deterministic bytes for the same input. */
sr_status sr_png_encode_rgb8(const uint8_t *rgb, int width, int height,
                             const char *scene_json, sr_bytes *out, sr_error *err);
/* The same on `threads` threads (0: OpenMP's default, as sr_render): the
 * same bytes for any thread count. sr_png_encode_rgb8 is this on one. */
sr_status sr_png_encode_rgb8_threads(const uint8_t *rgb, int width, int height, const char *scene_json,
                                     int threads, sr_bytes *out, sr_error *err);

/* ------------------------------------------------------------------- WebP */

/* An animated WebP written frame by frame (src/io/webp_io.c): frames of
 * width x height 8-bit RGB, shown at fps, lossy at quality (0-100) or
 * lossless, looping forever. finish hands over the file's bytes and frees
 * the film; abort frees it without them. */
typedef struct sr_webp_film sr_webp_film;
sr_status sr_webp_film_begin(int width, int height, int fps, int quality, int lossless, sr_webp_film **film,
                             sr_error *err);
sr_status sr_webp_film_add(sr_webp_film *film, const uint8_t *rgb, sr_error *err);
sr_status sr_webp_film_finish(sr_webp_film *film, sr_bytes *out, sr_error *err);
void sr_webp_film_abort(sr_webp_film *film);

/* Decodes an 8- or 16-bit PNG (any colour type) into RGB floats in [0,1]
 * (the file's own encoding, no gamma change) (malloc'd into *rgb, rows top first). Refuses images wider or
 * taller than max_side or with more than max_pixels pixels before decoding. */
sr_status sr_png_decode_rgbf(const uint8_t *data, size_t len, int max_side, long max_pixels,
                             float **rgb, int *width, int *height, sr_error *err);
sr_status sr_png_read_file(const char *path, int max_side, long max_pixels,
                           float **rgb, int *width, int *height, sr_error *err);

/* -------------------------------------------------------------- catalogue */

/* Where Debian's xplanet ships the Yale Bright Star Catalogue. */
#define SR_BSC_DEFAULT_PATH "/usr/share/xplanet/stars/BSC"
/* Lines read at most: the catalogue has 9102; more is not the catalogue. */
#define SR_BSC_MAX_STARS 100000

/* Loads xplanet's stars/BSC (Dec, RA, magnitude per line; theta = 90 - Dec,
 * phi = RA). malloc'd array into *stars. SR_EIO with a message naming the
 * path and the Debian package when the file is missing. */
sr_status sr_bsc_load(const char *path, sr_star **stars, size_t *n, sr_error *err);

/* ------------------------------------------------------------ trace JSON */

/* One traced ray as the JSON object `symray trace` prints and POST /v1/trace
 * returns: status, reason, sky {theta, phi (deg), direction [x,y,z]} or null,
 * swept (deg), order (= floor(swept / 180 deg)), method, frame, step, tau, b,
 * delta, steps, evaluations, iterations, rejected, h_max, h_final, r_min and
 * states [{step, s, r, angle (deg), x, y, z, H}]. Non-finite numbers are
 * written as null. malloc'd; NULL on allocation failure. */
char *sr_trace_to_json(const sr_integration *in, const sr_ray_result *res,
                       const sr_ray_state *states, size_t n_states);

/* How a traced pixel was answered: the keys `mode` ("table" | "direct"),
 * `mode_reason` (why the scene's mode was not used, or null), `table_error`
 * (mode table: the table's error estimate, rad for delta >= 1e-5, see
 * sr_table_info; else null) and `table_nodes` (else null). With a disk
 * (disk non-NULL): `crossings` [{psi (deg), r, inside, g (or null), order}],
 * every crossing of the plane z = 0 before the ray ended, and `disk_hit`
 * {psi, r, g, order}, the crossing that coloured the pixel, or null; without
 * one both are null. `disk_error`: mode table with a disk, the table's error
 * estimate for crossing radii (relative, in the bar's unit); else null.
 * `direction`: the ray's direction in the camera's (the eye's) frame,
 * `static_direction`: the same light's direction as the static observer at
 * the eye sees it (what was traced or looked up; equal for a static eye),
 * `doppler`: D = nu_eye / nu_static along it (null when has_direction is 0). */
typedef struct {
    sr_mode mode;
    const char *mode_reason;
    double table_error;
    long table_nodes;
    const sr_disk_report *disk;
    double disk_error; /* mode table with a disk: the table's disk estimate (key `disk_error`); else NaN */
    int has_direction;
    double direction[3], static_direction[3], doppler;
} sr_trace_mode;

/* sr_trace_to_json plus the mode keys (mode NULL: direct, no table);
 * sr_trace_to_json writes what this writes with mode NULL. */
char *sr_trace_to_json_mode(const sr_integration *in, const sr_ray_result *res,
                            const sr_ray_state *states, size_t n_states, const sr_trace_mode *mode);

/* ------------------------------------------------------ the registry */

/* The integrator registry as one JSON object: {"integrators": [{name,
 * summary, order, explicit, implicit, symplectic, adaptive, closed_form,
 * frames, default}], "default": {method, frame, step, tau}} (tau for rg = 1),
 * compact. `symray integrators --json` and GET /v1/integrators both write
 * these bytes. malloc'd; NULL on allocation failure. */
char *sr_integrators_to_json(void);

/* ------------------------------------------------- the shared request path
 * The CLI and the server both go through these, so `symray render` and
 * POST /v1/render cannot disagree. */

/* Builds the sky a scene names: stars / four-color / grid from the core,
 * bsc from SR_BSC_DEFAULT_PATH, image from "<sky_dir>/<sky.image>.png"
 * (sky_dir NULL: kind image is an error naming sky.image). */
sr_status sr_sky_from_scene(const sr_scene *scene, const char *sky_dir, sr_sky **sky,
                            sr_error *err);

/* SR_OK if the scene is a still (its animation fields the defaults), else a
 * 422 rule naming the first animation field given. */
sr_status sr_scene_check_still(const sr_scene *scene, sr_error *err);

/* Scene -> PNG bytes (canonical scene JSON in the PNG's tEXt); a still only. */
sr_status sr_render_png(const sr_scene *scene, const sr_sky *sky, const sr_render_control *ctl,
                        sr_bytes *png, sr_render_stats *stats, sr_error *err);

/* A film, frame by frame (sr_film_frame), into an animated WebP: each frame
 * rendered as a still (one table serves every frame from the same eye when
 * ctl->tables is set or, if it is NULL, a cache kept for the film), handed
 * to frame (if not NULL; nonzero return: stop with SR_ERR_CANCELLED) with
 * its still scene and pixels, then encoded. ctl->progress sees the whole
 * film's fraction. stats: the frames' sums (rays, steps, fates). */
typedef int (*sr_film_frame_fn)(void *ctx, int k, const sr_scene *frame, const uint8_t *rgb, int width, int height);
sr_status sr_render_film(const sr_scene *film, const sr_sky *sky, const sr_render_control *ctl,
                         sr_film_frame_fn frame, void *frame_ctx, sr_bytes *webp, sr_render_stats *stats,
                         sr_error *err);

/* Answers the centre of pixel (i, j) of the scene's camera the way the
 * scene's mode does (sr_scene_effective_mode): mode table looks it up in the
 * observer's deflection table (steps 0: nothing traced for the pixel), mode
 * direct traces it. States (max_states > 0: at most that many, evenly spread
 * over the ray, both ends included) need a traced ray, so they answer direct,
 * with mode_reason saying so. Returns the trace JSON (sr_trace_to_json_mode),
 * malloc'd into *json. */
sr_status sr_trace_pixel_json(const sr_scene *scene, int i, int j, int max_states, char **json,
                              sr_error *err);
/* The ray from the scene's eye along direction dir (the hole's axes, any
 * length), traced directly, as trace JSON (POST /v1/trace's `direction`). */
sr_status sr_trace_direction_json(const sr_scene *scene, const double dir[3], char **json, sr_error *err);

/* What a trace is given besides its scene, and what it reports back. */
typedef struct {
    sr_table_cache *tables;     /* mode table: the table from (and left in) here; NULL: one built for it */
    int max_states;             /* pixel traces: states to record (0: none) */
    const volatile int *cancel; /* polled inside the ray (sr_ray_setup.cancel); NULL: never */
    long steps;                 /* out: the traced ray's steps (0 when looked up in the table) */
} sr_trace_control;
/* sr_trace_pixel_json and sr_trace_direction_json with a control (NULL: the
 * plain calls'); SR_ECANCELLED when ctl->cancel was raised. */
sr_status sr_trace_pixel_json_ctl(const sr_scene *scene, int i, int j, sr_trace_control *ctl, char **json,
                                  sr_error *err);
sr_status sr_trace_direction_json_ctl(const sr_scene *scene, const double dir[3], sr_trace_control *ctl,
                                      char **json, sr_error *err);

/* The most bytes sr_trace_to_json_mode writes for one ray: a fixed part (its
 * numbers at 17 digits, the names, up to SR_MAX_CROSSINGS crossings) plus
 * each recorded state. The one owner of a trace's size: the service bounds a
 * reply by it before tracing. */
#define SR_TRACE_JSON_FIXED_MAX 4096
#define SR_TRACE_JSON_STATE_MAX 240
size_t sr_trace_json_bound(long n_states);

#endif
