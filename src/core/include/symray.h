/* symray.h — the public contract of libsymray, the physics core.
 *
 * Owns: the Schwarzschild ray tracer (integrator registry, ray loop, exact
 * reference), the camera, the skies and the render loop. Knows nothing of
 * HTTP, JSON or PNG: those live in src/io and src/server and use only this
 * header. No mutable globals; errors are values (sr_status + sr_error).
 *
 * Units: G = c = 1; every length (rg, observer r, sky radius, tau) is in one
 * unit chosen by the caller. Angles are radians in this API, except the
 * scene struct, whose fields carry what a user types (degrees).
 */
#ifndef SYMRAY_H
#define SYMRAY_H

#include <stddef.h>
#include <stdint.h>

#define SYMRAY_VERSION "0.1.0"

/* ------------------------------------------------------------------ errors */

typedef enum {
    SR_OK = 0,
    SR_EINVAL,     /* a parameter broke a rule; sr_error names it */
    SR_ENOMEM,     /* an allocation failed */
    SR_ECANCELLED, /* the caller's cancel flag was raised */
    SR_EIO         /* a file could not be read */
} sr_status;

/* What went wrong, as data: a caller acts on the kind (the service maps
 * each kind to its HTTP answer in one table), shows the message, and names
 * the field, the rule and the bounds without reading the message's text. */
typedef enum {
    SR_ERR_NONE = 0,
    SR_ERR_SYNTAX,        /* the text is not well-formed (JSON that does not parse) */
    SR_ERR_UNKNOWN_FIELD, /* a member no parameter declares */
    SR_ERR_TYPE,          /* a value of the wrong type, or not one of the choices */
    SR_ERR_RANGE,         /* a value outside its bounds (min, max below) */
    SR_ERR_RULE,          /* a rule between fields or on a value's form (rule below) */
    SR_ERR_NOT_FOUND,     /* names something that does not exist (a stored sky) */
    SR_ERR_LIMIT,         /* larger than the library handles (pixels, states, a file) */
    SR_ERR_FORMAT,        /* data not in the format it claims (a PNG, the star catalogue) */
    SR_ERR_MEMORY,        /* an allocation failed */
    SR_ERR_IO,            /* a file could not be opened or read */
    SR_ERR_CANCELLED,     /* the caller's cancel flag was raised */
    SR_ERR_INTERNAL       /* a caller broke the API's contract (a NULL output, say) */
} sr_error_kind;

typedef struct {
    sr_error_kind kind;
    char field[64];    /* dotted scene path ("camera.fov") or member, or "" */
    char rule[192];    /* the rule broken, without the value that broke it
                          ("observer.r must be greater than rg"); "" when the
                          field's own declared range or choices are the rule */
    int has_bounds;    /* kind RANGE: the bounds the value had to be within */
    int min_exclusive; /* the value had to be > min (else >= min) */
    double min, max;
    char message[256]; /* one sentence for a person: the rule and what was got */
} sr_error;

/* Each fills err (if not NULL) and returns the status its kind implies:
 * SR_ENOMEM for memory, SR_EIO for I/O, SR_ECANCELLED for cancelled, else
 * SR_EINVAL. The message is made in one place (error.c) from the data: the
 * rule, then " (got ...)" from the printf-style rest when it is not empty,
 * then a full stop. sr_fail's text is the whole message. */
sr_status sr_fail(sr_error *err, sr_error_kind kind, const char *field, const char *fmt, ...)
    __attribute__((format(printf, 4, 5)));
/* A value outside [min, max] (or (min, max]; max INFINITY: no upper bound):
 * kind RANGE with the bounds, the rule said in words from them and unit
 * ("camera.fov must be greater than 0 and at most 179.9 degrees (got 500).");
 * the rest is what was got. */
sr_status sr_fail_range(sr_error *err, const char *field, double min, double max, int min_exclusive,
                        const char *unit, const char *fmt, ...) __attribute__((format(printf, 7, 8)));
/* A broken rule, stated in words with the values it depends on
 * ("observer.r must be greater than rg = 1"), kept as data; the rest is
 * what was got ("0.5"). kind is usually SR_ERR_RULE; SR_ERR_RANGE for a
 * bound that depends on other fields ("crop.x must be in [0, camera.width
 * - 1 = 63]": sr_error_bounds adds it). */
sr_status sr_fail_rule(sr_error *err, sr_error_kind kind, const char *field, const char *rule, const char *fmt,
                       ...) __attribute__((format(printf, 5, 6)));
/* Adds bounds to an error already filled. */
void sr_error_bounds(sr_error *err, double min, double max, int min_exclusive);
/* The status a kind implies (as sr_fail returns). */
sr_status sr_error_status(sr_error_kind kind);
const char *sr_error_kind_name(sr_error_kind kind);
const char *sr_status_name(sr_status s);

/* --------------------------------------------------------------- constants */

#define SR_PHOTON_SPHERE 1.5                  /* r / rg */
#define SR_CRITICAL_B    2.598076211353316    /* b_c / rg = 3 sqrt(3) / 2 */

/* ------------------------------------------------------------ integrators */

typedef enum { SR_FRAME_PLANAR = 0, SR_FRAME_GLOBAL = 1 } sr_frame;
typedef enum { SR_STEP_FIXED = 0, SR_STEP_HYBRID = 1 } sr_step_policy;

enum {
    SR_METHOD_EXPLICIT = 1u << 0,
    SR_METHOD_IMPLICIT = 1u << 1,
    SR_METHOD_SYMPLECTIC = 1u << 2,
    SR_METHOD_ADAPTIVE = 1u << 3,
    SR_METHOD_CLOSED_FORM = 1u << 4 /* `exact`: no steps at all */
};
enum { SR_FRAMES_PLANAR = 1u << SR_FRAME_PLANAR, SR_FRAMES_GLOBAL = 1u << SR_FRAME_GLOBAL };

struct sr_method_ops; /* private: src/core/integrator.h */

/* One row of the integrator registry (GSL's gsl_odeiv2_step_type in spirit). */
typedef struct sr_method {
    const char *name;    /* "yoshida6-grouped", "s4", "rk4", ... */
    const char *summary; /* one line for `symray integrators` and the API */
    int order;
    unsigned flags;  /* SR_METHOD_* */
    unsigned frames; /* SR_FRAMES_* this method supports */
    const struct sr_method_ops *ops;
    /* The base step (integrator.tau) in units of rg when none is given:
     * the method's own, since how large a step can be at a given accuracy
     * depends on its order and error constant (sr_method_default_tau). */
    double tau_rg;
} sr_method;

size_t sr_method_count(void);
const sr_method *sr_method_at(size_t i);
const sr_method *sr_method_find(const char *name); /* NULL if unknown */
const char *sr_frame_name(sr_frame f);
const char *sr_step_policy_name(sr_step_policy p);

/* ---------------------------------------------------------------- the ray */

typedef enum {
    SR_RAY_ESCAPED = 0, /* reached the sky; sky[] holds where, to the method's accuracy */
    SR_RAY_CAPTURED,    /* inside the photon sphere moving inward: falls in */
    SR_RAY_MAX_STEPS,   /* step budget spent before a fate */
    SR_RAY_FAILED,      /* the method broke down; reason says how */
    SR_RAY_UNDECIDED    /* |b - b_c| below what the method can resolve */
} sr_ray_status;

typedef enum {
    SR_REASON_NONE = 0,
    SR_REASON_SKY,             /* escaped: landed on r = R */
    SR_REASON_TAIL,            /* escaped: sky at infinity, analytic weak-field tail */
    SR_REASON_PHOTON_SPHERE,   /* captured: r < 1.5 rg, moving inward */
    SR_REASON_HORIZON,         /* failed: reached r <= rg */
    SR_REASON_POLE,            /* failed: global frame too close to a pole */
    SR_REASON_STEP_TOO_LARGE,  /* failed: H3 flow left its domain (k <= 0) */
    SR_REASON_NON_FINITE,      /* failed: the state became NaN or infinite */
    SR_REASON_NO_CONVERGENCE,  /* failed: implicit iteration did not converge */
    SR_REASON_STEP_UNDERFLOW,  /* failed: adaptive step fell below its floor */
    SR_REASON_KNIFE_EDGE,      /* undecided: |delta| within the method's error */
    SR_REASON_STEP_LIMIT,      /* max_steps */
    SR_REASON_INACCURATE       /* escaped or captured, but error_estimate > SR_INACCURATE_RAD */
} sr_ray_reason;

/* A ray whose error estimate (sr_ray_result.error_estimate) passes this many
 * radians on the sky keeps its fate but says so: reason inaccurate. */
#define SR_INACCURATE_RAD 1e-4

const char *sr_ray_status_name(sr_ray_status s);
const char *sr_ray_reason_name(sr_ray_reason r);
/* Why a ray ended, for a person ("it came inside the photon sphere ..."). */
const char *sr_ray_reason_phrase(sr_ray_reason r);

/* How to integrate one ray. */
typedef struct {
    const sr_method *method;
    sr_frame frame;
    sr_step_policy step;
    double tau;                 /* step (fixed), base step (hybrid), first step (adaptive) */
    double tolerance;           /* adaptive methods: local error tolerance */
    double iteration_tolerance; /* implicit methods: fixed-point tolerance */
    int max_iterations;         /* implicit methods: iteration cap per step */
    long max_steps;             /* full steps per ray */
} sr_integration;

/* Fills the defaults: the registry's first method (kahanli8-grouped),
 * planar, hybrid, and its default tau for rg = 1 (sr_default_tau). */
void sr_integration_defaults(sr_integration *in);
/* The bounds of the integration settings, declared once: the core checks
 * them (sr_integration_validate) and the io layer's parameter table reads
 * the same constants. The largest tau is the largest rg (1e6), so every
 * method's default step (sr_method.tau_rg, each below 1) is valid at every rg. */
#define SR_MAX_TAU 1e6                  /* integrator.tau in (0, SR_MAX_TAU] */
#define SR_TOLERANCE_MIN 1e-14          /* integrator.tolerance in [MIN, MAX] */
#define SR_TOLERANCE_MAX 0.1
#define SR_ITERATION_TOLERANCE_MIN 1e-16 /* integrator.iteration_tolerance in [MIN, MAX] */
#define SR_ITERATION_TOLERANCE_MAX 1e-3
#define SR_MAX_ITERATIONS 1000          /* integrator.max_iterations in [1, SR_MAX_ITERATIONS] */
#define SR_MAX_STEPS 100000000L         /* integrator.max_steps in [1, SR_MAX_STEPS] */
/* Method m's default step for a hole of radius rg: m->tau_rg x rg (x 1
 * for rg = 0). Every length near the hole scales with rg, so a step in
 * units of rg keeps the accuracy the same at any rg. NULL: the default
 * method's. sr_default_tau: the default method's. */
double sr_method_default_tau(const sr_method *m, double rg);
double sr_default_tau(double rg);
/* Checks ranges and method/frame compatibility. */
sr_status sr_integration_validate(const sr_integration *in, sr_error *err);

/* Geometry of one ray: a static observer at position P (hole at the origin)
 * looking along d, a unit vector of its local orthonormal frame expressed in
 * the hole's Cartesian axes (the flat spherical unit vectors at P). */
typedef struct {
    double rg;
    double position[3]; /* P; |P| > rg */
    double direction[3];
    double sky_radius; /* R > |P|, or INFINITY */
    /* A disk's needs (0: none): record where the ray crosses the plane
     * z = 0 of the hole's axes (sr_ray_result.crossing), and integrate at
     * least out to keep_until_r before the weak-field tail of a sky at
     * infinity takes over (so crossings out there are traced too). */
    int plane_crossings;
    double keep_until_r;
    /* Optional (NULL: never): a flag polled every SR_CANCEL_POLL_STEPS steps;
     * once raised the ray stops and sr_trace_ray answers SR_ECANCELLED. One
     * ray of a tiny step can take minutes: its caller's deadline and hang-up
     * must reach inside it. */
    const volatile int *cancel;
} sr_ray_setup;
#define SR_CANCEL_POLL_STEPS 1024

/* One crossing of the plane z = 0: at in-plane angle psi swept from the eye
 * (its order is floor(psi / pi)), at radius r. */
typedef struct {
    double psi, r;
} sr_crossing;

/* A ray records at most this many crossings (enough for images of order 8). */
#define SR_MAX_CROSSINGS 16

/* The in-plane angle, in (0, pi], at which a ray in the plane of e1 (the
 * eye's unit position) and e2 (the unit direction across e1 its ray turns
 * toward) first meets z = 0, from their z parts; later crossings follow
 * every pi. NaN when the orbit plane is z = 0 itself. The one rule the
 * tracer and the table share. */
double sr_plane_first_crossing(double e1z, double e2z);

typedef struct {
    sr_ray_status status;
    sr_ray_reason reason;
    double sky[3];      /* unit vector where the ray meets the sky (escaped only) */
    double swept;       /* in-plane angle swept from the eye to the sky point (rad) */
    double b;           /* impact parameter |L| / E */
    double delta;       /* b / b_c - 1 (NaN when rg = 0) */
    long steps;         /* full composition steps, landing included */
    long evaluations;   /* right-hand side or kick evaluations */
    long iterations;    /* implicit methods: fixed-point iterations */
    long rejected;      /* adaptive rejections + step shrinks */
    double h_max;       /* max |H| along the ray (H = 0 exactly) */
    double h_final;     /* H at the end */
    double r_min;       /* smallest r reached */
    /* The ray's error (rad): the angle between its sky point and the closed
     * form's (sr_exact_swept) for the same direction; pi if the closed form
     * gives the other fate, 0 for two captures and for `exact` itself; NaN
     * when there is nothing to compare (a failed or undecided ray, or the
     * closed form at its knife edge). A table's answer carries its
     * interval's estimate instead (docs/physics.md, "The error estimate"). */
    double error_estimate;
    int n_crossings;    /* setup.plane_crossings: the crossings before the ray ended, in order */
    sr_crossing crossing[SR_MAX_CROSSINGS];
} sr_ray_result;

/* One recorded state along a ray (for `symray trace --states`). */
typedef struct {
    long step;
    double s;     /* affine parameter */
    double r;
    double angle; /* in-plane angle from the eye's radial direction (rad) */
    double x, y, z;
    double h;
} sr_ray_state;

/* Called after the initial state and after every step; return nonzero to stop. */
typedef int (*sr_state_fn)(void *ctx, const sr_ray_state *st);

/* Traces one ray backwards from the eye. Never allocates. SR_ECANCELLED
 * (out is then not a result) when setup->cancel was raised on the way. */
sr_status sr_trace_ray(const sr_integration *in, const sr_ray_setup *setup,
                       sr_ray_result *out, sr_state_fn on_state, void *ctx,
                       sr_error *err);

/* The closed-form reference (Carlson R_F): in-plane angle swept by a light
 * ray from r0 to R (R may be INFINITY), impact parameter b >= 0, leaving
 * outward (outgoing = 1) or inward (0). Returns SR_RAY_ESCAPED with *swept,
 * SR_RAY_CAPTURED, or SR_RAY_UNDECIDED when |b/b_c - 1| is below the
 * double-precision knife edge. rg = 0 gives straight lines. */
sr_ray_status sr_exact_swept(double rg, double r0, double R, double b,
                             int outgoing, double *swept);

/* Where the exact ray crosses a plane through the hole: the crossings at
 * the in-plane angles psi0 + k pi (k = 0, 1, ...; those > 0 and before the
 * ray ends: at the sky sphere R, or captured at r = 1.5 rg moving inward),
 * at most max of them, into psi[] and r[] in order. Returns how many, or -1
 * for an undecided ray (|b/b_c - 1| at the knife edge) or arguments outside
 * the contract (rg > 0 here). Each radius is found by bisection on the exact
 * swept angle to rounding. */
int sr_exact_crossings(double rg, double r0, double R, double b, int outgoing, double psi0, int max,
                       double *psi, double *r);

/* ---------------------------------------------------------------- scenes */

typedef enum {
    SR_SKY_STARS = 0, /* embedded deterministic star field */
    SR_SKY_BSC,       /* Yale Bright Star Catalogue (xplanet's stars/BSC) */
    SR_SKY_FOUR_COLOR,/* the paper's Fig. 7 */
    SR_SKY_GRID,      /* lines every 15 degrees */
    SR_SKY_IMAGE,     /* equirectangular image */
    SR_SKY_UNIFORM    /* an isotropic blackbody at sky.temperature: light, shifted like every light */
} sr_sky_kind;
#define SR_SKY_KINDS (SR_SKY_UNIFORM + 1)

const char *sr_sky_kind_name(sr_sky_kind k);

/* A geometrically thin accretion disk in the hole's equatorial plane z = 0
 * (src/core/disk.c; docs/physics.md, "The thin disk"). */
typedef enum { SR_DISK_NONE = 0, SR_DISK_THIN = 1 } sr_disk_kind;
typedef enum {
    SR_EMISSION_PAGE_THORNE = 0, /* the Page-Thorne flux: a blackbody at T(r) proportional to F(r)^(1/4) */
    SR_EMISSION_UNIFORM = 1,     /* every point a blackbody at disk.temperature in its own frame */
    SR_EMISSION_CHECKER = 2      /* painted bands every 1 rg in r and 15 deg in phi: geometry, not light */
} sr_disk_emission;
typedef enum {
    SR_OPACITY_OPAQUE = 0,      /* a ray ends at its first crossing inside the annulus */
    SR_OPACITY_TRANSPARENT = 1  /* optically thin: every crossing inside adds its light, the ray goes on */
} sr_disk_opacity;

/* A film's path (animation.path): how frame k's scene follows from the
 * film's (src/core/film.c). */
typedef enum {
    SR_FILM_ORBIT = 0,  /* once round the eye's circular orbit, equal steps of orbital angle */
    SR_FILM_INFALL = 1, /* radial free fall from observer.r to animation.to_r, equal steps of proper time */
    SR_FILM_ZOOM = 2,   /* the ladder's zoom toward the shadow's edge, rung from_rung for rungs rungs */
    SR_FILM_TURN = 3    /* the camera's yaw once round */
} sr_film_path;

/* How the eye moves (src/core/observer.c; docs/physics.md, "The moving eye"). */
typedef enum {
    SR_MOTION_STATIC = 0,  /* at rest in the hole's frame (the static observer) */
    SR_MOTION_ORBIT = 1,   /* a circular geodesic along z x r-hat: v = sqrt(M / (r - 2M)) */
    SR_MOTION_INFALL = 2,  /* radial free fall from rest at infinity: v = sqrt(rg / r) inward */
    SR_MOTION_VELOCITY = 3 /* observer.velocity, as the static observer measures it */
} sr_motion;

const char *sr_motion_name(sr_motion m);

/* How a render finds each pixel's sky point. */
typedef enum {
    SR_MODE_TABLE = 0, /* one deflection table per observer, then a lookup and a rotation per pixel */
    SR_MODE_DIRECT = 1 /* every pixel's ray traced (the paper's way; validation, frame global) */
} sr_mode;

/* What a render draws. */
typedef enum {
    SR_OUTPUT_IMAGE = 0, /* the sky as seen */
    SR_OUTPUT_ORDER = 1, /* each pixel coloured by its order floor(swept / 180 deg), with a legend */
    /* Per-pixel diagnostics: need every ray traced, so they always render in
     * mode direct (sr_scene_effective_mode says why). Log scales are fixed
     * per output (SR_DIAG_*), so a scene always gives the same bytes. */
    SR_OUTPUT_STEPS = 2,       /* steps per pixel (max over its samples) */
    SR_OUTPUT_HAMILTONIAN = 3, /* max |H| along the ray (max over samples) */
    SR_OUTPUT_ERROR = 4,       /* angle (rad) between the sky point and `exact`'s (max over samples) */
    SR_OUTPUT_STATUS = 5,      /* a colour per fate and reason (the worst of its samples) */
    SR_OUTPUT_REDSHIFT = 6     /* disk pixels by g = nu_obs / nu_emit on a fixed log scale 0.25-2 */
} sr_output;

/* 1 for the outputs that need every ray traced (steps, hamiltonian, error, status). */
int sr_output_is_diagnostic(sr_output o);
/* What an output's legend says it shows, and in what scale ("log10 |H|",
 * "why rays ended", ...): written at the start of the legend drawn in the
 * image (in capitals), and served beside the output in /openapi.json. NULL
 * for an output without a legend (image). */
const char *sr_output_legend(sr_output o);

const char *sr_mode_name(sr_mode m);
const char *sr_output_name(sr_output o);

/* camera.samples (n x n rays per pixel) is at most this. */
#define SR_MAX_SAMPLES 16

/* A scene as a user writes it (angles in degrees). Plain value struct. */
typedef struct {
    double rg;
    struct {
        double r, theta, phi;
        sr_motion motion;
        double velocity[3]; /* motion velocity: [vx, vy, vz] in the hole's axes, |v| < 1 */
        int velocity_set;   /* 0: null (every other motion) */
    } observer;
    struct {
        double forward[3];
        int forward_set; /* 0: toward the hole */
        double up[3];
        double fov;      /* horizontal, degrees */
        int width, height, samples;
        double exposure; /* stops, for emitted light (the disk): never automatic */
    } camera;
    struct {
        sr_sky_kind kind;
        double radius;   /* INFINITY: at infinity */
        double temperature; /* K: kind uniform's blackbody, seen by a static eye at the sky sphere */
        char image[64];  /* name of a stored sky (kind image) */
    } sky;
    struct {
        sr_disk_kind kind;
        double inner, outer; /* the annulus, lengths; not given they follow rg (sr_scene_sync_follows) */
        int inner_given, outer_given;
        sr_disk_emission emission;
        double temperature;  /* K: the hottest emitter-frame temperature (page-thorne), or everywhere (uniform) */
        sr_disk_opacity opacity;
    } disk;
    sr_integration integrator;
    /* 0: integrator.tau follows rg (sr_default_tau, kept by
     * sr_scene_sync_follows); 1: the user gave it, an absolute length. */
    int tau_given;
    sr_mode mode;
    sr_output output;
    double table_tolerance; /* rad: the table's interpolation error bar (see the table section) */
    /* A window of the image, in pixels of the full camera.width x
     * camera.height image (x right and y down from its top-left corner):
     * only the window is rendered, and the output is crop.width x
     * crop.height. width = height = 0 (the default): no crop, the whole
     * image. Each pixel is the one the whole image has there, so tiles
     * rendered separately stitch into exactly the whole image's pixels
     * (outputs order and status draw their legend, in full-image position,
     * from what the tile itself shows). */
    struct {
        int x, y, width, height;
    } crop;
    /* A film (GET /v1/animation.webp, symray animate): the scene is its
     * first frame's, and these say how the rest follow. Still renders take
     * the defaults only (sr_scene_is_still). */
    struct {
        sr_film_path path;
        int frames, fps;
        double to_r; /* infall's end; not given, 1.1 rg and follows rg */
        int to_r_given;
        int from_rung, rungs; /* zoom */
        int quality;          /* lossy WebP quality, 0-100 */
        int lossless;         /* 0 or 1 */
    } animation;
} sr_scene;

void sr_scene_defaults(sr_scene *s);
/* Sets the fields that follow rg and were not given (integrator.tau:
 * sr_default_tau; disk.inner, disk.outer: sr_default_disk_inner/outer):
 * call after changing rg (the io layer does after every field it stores). */
void sr_scene_sync_follows(sr_scene *s);
/* The disk's annulus when not given: the ISCO (3 rg) to 15 rg. */
#define SR_DISK_INNER_RG 3.0
#define SR_DISK_OUTER_RG 15.0
double sr_default_disk_inner(double rg);
double sr_default_disk_outer(double rg);
/* disk.temperature and camera.exposure bounds (the parameter table reads them). */
#define SR_DISK_T_MIN 500.0
#define SR_DISK_T_MAX 100000.0
#define SR_EXPOSURE_MAX 20.0
/* sky.temperature (kind uniform) bounds and default. */
#define SR_SKY_T_MIN 500.0
#define SR_SKY_T_MAX 100000.0
#define SR_SKY_T_DEFAULT 5800.0
/* Checks the rules that tie fields together (rg < r < sky.radius, ...). */
sr_status sr_scene_validate(const sr_scene *s, sr_error *err);
/* animation.to_r when not given: 1.1 rg. */
#define SR_FILM_TO_R_RG 1.1
double sr_default_film_to_r(double rg);
/* The parameter table's bounds for a film. */
#define SR_FILM_MAX_FRAMES 600
#define SR_FILM_MAX_FPS 60
#define SR_FILM_MIN_RUNG 3
/* 1 if name may be sky.image, the name of a stored sky:
 * ^[A-Za-z0-9][A-Za-z0-9_.-]{0,62}$ with no "..", so it names a file in one
 * directory and nothing outside it. SR_SKY_NAME_PATTERN is the same rule as
 * an ECMA-262 pattern, published in /openapi.json for clients to check with. */
int sr_sky_name_valid(const char *name);
#define SR_SKY_NAME_PATTERN "^(?!.*\\.\\.)[A-Za-z0-9][A-Za-z0-9_.-]{0,62}$"

/* The window a render draws, in full-image pixels: the crop, or the whole
 * image when there is none. Any pointer may be NULL. */
void sr_scene_window(const sr_scene *s, int *x, int *y, int *width, int *height);

/* The mode that will answer for this scene. A deflection table lives in one
 * orbit plane, so `integrator.frame: global` (whose pole behaviour is the
 * point of choosing it) is always traced per pixel: mode table with frame
 * global renders direct, and *reason (if not NULL) says why; otherwise
 * *reason is NULL and the scene's own mode is returned. */
sr_mode sr_scene_effective_mode(const sr_scene *s, const char **reason);

/* -------------------------------------------------------------- the cost
 * What a render will cost before it runs, in ray-steps (src/core/estimate.c
 * says how the model was calibrated): the one cost model that admission,
 * the service's estimate endpoint and the page read. */

typedef struct {
    sr_mode mode;         /* the mode that will answer (sr_scene_effective_mode) */
    double rays;          /* samples drawn: window pixels x samples^2 */
    double ray_steps;     /* expected steps to trace one sample directly */
    double steps_per_ray; /* per sample of this render: 1 for a table lookup, else ray_steps */
    double table_steps;   /* building the deflection table the render needs (0: none) */
    double cost;          /* rays x steps_per_ray + table_steps */
} sr_estimate;

/* Expected steps to trace one ray of the scene (by its step rule, tau or
 * tolerance and distances; at most integrator.max_steps; 1 when nothing is
 * integrated). */
double sr_estimate_ray_steps(const sr_scene *s);
/* Rays, in units of one of its pixels' rays, that building the scene's
 * deflection table traces: from table_tolerance and the integrator's own
 * noise (its order and tau, or its tolerance); 0 without a hole. */
double sr_estimate_table_rays(const sr_scene *s);
void sr_estimate_scene(const sr_scene *s, sr_estimate *out);
/* A film's: its frames' rays and tables (one table for every path but
 * infall, which needs one a frame) and the encoding of its pixels. */
void sr_estimate_film(const sr_scene *film, sr_estimate *out);

/* ------------------------------------------------------------- colour
 * Light with a spectrum (src/core/colour.c; docs/physics.md, "Light and
 * colour"). A blackbody at temperature T seen with a frequency shift s is
 * exactly a blackbody at s T, brightness included. */

/* CIE 1931 XYZ of a blackbody at T kelvin, Planck's law integrated against
 * the 2-degree colour-matching functions (360-830 nm, 10 nm), up to one
 * constant factor (ratios of Y are luminance ratios). */
void sr_blackbody_xyz(double T, double xyz[3]);
/* XYZ (D65) to linear sRGB. */
void sr_xyz_to_linear_srgb(const double xyz[3], double rgb[3]);

/* ------------------------------------------------------------ the disk
 * The thin disk's light (src/core/disk.c; docs/physics.md, "The thin
 * disk"). Matter on prograde circular geodesics about +z (Omega =
 * sqrt(M / r^3), M = rg / 2). */

/* The Page-Thorne flux of a Schwarzschild disk at r (in units of M),
 * divided by its largest value (near r = 9.55 M): 0 at and inside the ISCO
 * (r = 6 M), at most 1. */
double sr_page_thorne_flux(double r_over_m);
/* The emitter-frame temperature at radius r of the scene's disk:
 * disk.temperature x F(r)^(1/4) (page-thorne), or disk.temperature (uniform). */
double sr_disk_emitter_temperature(const sr_scene *s, double r);
/* g = nu_obs / nu_emit of light from the disk at radius r reaching a static
 * eye at r_obs, lz = L_z / E of the photon as it travels from the disk to
 * the eye: sqrt(1 - 3M/r) / (sqrt(1 - rg/r_obs) (1 - Omega lz)). */
double sr_disk_redshift(double rg, double r, double r_obs, double lz);

/* One crossing of the plane z = 0 as the scene's disk sees it. */
typedef struct {
    double psi, r;  /* the in-plane angle swept from the eye (rad) and the radius */
    double g;       /* nu_obs / nu_emit there (inside the annulus; NaN outside) */
    int inside;     /* disk.inner <= r <= disk.outer */
    int order;      /* floor(psi / pi), the sky's definition */
} sr_disk_crossing;

/* What a ray's crossings (sr_ray_result.crossing) meet of the scene's disk. */
typedef struct {
    int n;   /* crossings before the ray ended */
    int hit; /* the crossing that colours the pixel: the first inside one; -1: none */
    sr_disk_crossing crossing[SR_MAX_CROSSINGS];
} sr_disk_report;

/* The report of the ray from the scene's eye (unit position e1) along unit
 * static-frame direction d, whose result res holds its crossings and impact
 * parameter; doppler: the eye's D along it (1 for a static eye), which every
 * g gains. */
void sr_disk_report_ray(const sr_scene *s, const double e1[3], const double d[3], const sr_ray_result *res,
                        double doppler, sr_disk_report *out);
/* The azimuth in [0, 2 pi), in the hole's axes, of the point at in-plane
 * angle psi on the ray from the eye (unit position e1) along unit direction d. */
double sr_disk_crossing_phi(const double e1[3], const double d[3], double psi);

/* ---------------------------------------------------------------- camera */

/* Pinhole camera (the exact convention). Its frame is the eye's:
 * the static observer's, boosted by velocity without rotation, so forward,
 * right and up are components along the hole's axes in the eye's frame and
 * sr_camera_direction gives a direction there (sr_aberrate maps it to the
 * static frame that rays are traced in). */
typedef struct {
    double position[3];
    double forward[3], right[3], up[3];
    double tan_half_fov;
    int width, height;
    int moving;         /* observer.motion is not static (velocity may still be 0: infall with rg = 0) */
    double velocity[3]; /* the eye's velocity, measured by the static observer (sr_observer_velocity) */
} sr_camera;

sr_status sr_camera_from_scene(const sr_scene *s, sr_camera *cam, sr_error *err);
/* The tracer's setup for a ray from the scene's eye (cam->position): rg,
 * the sky, and what the scene's disk needs traced (plane crossings out to
 * its rim). The direction is the caller's. The one place a scene becomes a
 * setup: render, trace and calibration all start here. */
void sr_ray_setup_from_scene(const sr_scene *s, const sr_camera *cam, sr_ray_setup *setup);
/* Direction through image point (x, y) in pixels; the centre of pixel (i, j)
 * is (i + 0.5, j + 0.5); i = 0 left, j = 0 top. */
void sr_camera_direction(const sr_camera *cam, double x, double y, double d[3]);

/* ------------------------------------------------------------ the moving eye
 * (src/core/observer.c; docs/physics.md, "The moving eye"). Directions are
 * unit vectors toward the source, in the hole's axes; v is the eye's
 * velocity measured by the static observer at its position, |v| < 1. */

/* The velocity observer.motion gives (a valid scene: sr_scene_validate). */
void sr_observer_velocity(const sr_scene *s, double v[3]);
/* Aberration: the direction d' seen by an eye moving with v, as the static
 * observer sees it, d = [(d'par - v) + d'perp / gamma] / (1 - v.d').
 * Returns the Doppler factor D = nu_eye / nu_static = 1 / (gamma (1 - v.d')).
 * Its inverse is the boost by -v. */
double sr_aberrate(const double v[3], const double d_moving[3], double d_static[3]);
/* D from the static direction: gamma (1 + v.d). */
double sr_doppler_static(const double v[3], const double d_static[3]);
/* The shift s = nu_eye / nu_emit of light from a static source on the sky
 * sphere (radius R, INFINITY: at infinity) seen with Doppler factor D by an
 * eye at r_obs: D sqrt(1 - rg/R) / sqrt(1 - rg/r_obs). */
double sr_sky_shift(double rg, double r_obs, double sky_radius, double doppler);

/* The eye's local frame from the metric: its 4-velocity u and its spatial
 * legs along the hole's axes (the static legs boosted from n to u), with
 * components on (t, r, theta-hat, phi-hat), where the metric is
 * diag(-f, 1/f, 1, 1). Mode direct starts its rays here, not from
 * sr_aberrate, so the two modes check each other. */
typedef struct {
    double f;                     /* 1 - rg / r at the eye */
    double u[4], n[4];            /* the eye's and the static observer's 4-velocities */
    double leg[3][4];             /* the eye's legs along x, y, z */
    double er[3], eth[3], eph[3]; /* r-hat, theta-hat, phi-hat at the eye, in the hole's axes */
} sr_observer_frame;

void sr_observer_frame_from_scene(const sr_scene *s, sr_observer_frame *frame);
/* The static direction of the light an eye sees along d_cam (its frame's
 * unit direction), from the photon's 4-momentum projected on the static
 * observer; returns D, the ratio of the two energies. */
double sr_observer_frame_direction(const sr_observer_frame *frame, const double d_cam[3], double d_static[3]);

/* ------------------------------------------------------------------- sky */

typedef struct sr_sky sr_sky;

/* One catalogue star: direction as colatitude theta and longitude phi (rad). */
typedef struct {
    double theta, phi;
    float magnitude;
} sr_star;

sr_sky *sr_sky_new_stars(void);                 /* embedded field */
sr_sky *sr_sky_new_four_color(void);
sr_sky *sr_sky_new_grid(void);
/* sky.kind uniform: samples black; the render draws its light from the
 * scene (sky.temperature, shifted per sample). */
sr_sky *sr_sky_new_uniform(void);
/* Copies the catalogue. */
sr_sky *sr_sky_new_catalogue(const sr_star *stars, size_t n);
/* Copies w*h*3 floats in [0,1] (the file's own encoding, no gamma change),
 * rows top (theta = 0) first; sampled bilinearly with u = 1 - phi/360deg,
 * v = theta/180deg so a panorama is not mirrored when seen from inside. */
sr_sky *sr_sky_new_image(const float *rgb, int w, int h);
void sr_sky_free(sr_sky *sky); /* NULL is a no-op */
/* Colour (display RGB in [0,1]) seen along unit direction dir, the sky as
 * a map (stars as small discs). Thread-safe. A sky that draws lines
 * (sr_sky_draws_lines) draws them as a pixel of SR_SKY_POINT_FOOTPRINT
 * would see them (sr_sky_sample_footprint). */
void sr_sky_sample(const sr_sky *sky, const double dir[3], float rgb[3]);

/* A sample's footprint on the sky, for the skies that draw lines: the sky
 * angle (rad) its pixel spans across a line of latitude (theta, along
 * theta-hat) and across a meridian (phi, along phi-hat, an arc), and the
 * pixel's samples per edge n (each sample covers 1/n of the pixel's span).
 * The rule (docs/physics.md, the sky): a line is an ideal great or small
 * circle drawn 1 pixel wide, half-width h = min(span / 2, spacing / 20)
 * on the sky, and each sample is the line's coverage of its own box
 * (span / n wide) across it, as is a colour edge (the four-colour sky's
 * quadrants); so a line is one pixel wide and unbroken at any zoom, never
 * darkens the cells it does not cross, and where a pixel spans many cells
 * the net averages to its mean ink 2h / spacing instead of aliasing. */
typedef struct {
    double theta, phi; /* rad of sky a pixel spans across a parallel / a meridian; > 0 */
    int n;             /* samples per pixel edge, >= 1 */
} sr_sky_footprint;
#define SR_SKY_POINT_FOOTPRINT 1.6e-3 /* rad: sr_sky_sample's pixel, 0.094 deg (640 px over 60 deg) */
int sr_sky_draws_lines(const sr_sky *sky);
/* sr_sky_sample for a sample of footprint fp (NULL: SR_SKY_POINT_FOOTPRINT);
 * skies without lines ignore it. */
void sr_sky_sample_footprint(const sr_sky *sky, const double dir[3], const sr_sky_footprint *fp, float rgb[3]);
/* What a render draws under its point stars: a star sky's diffuse part
 * alone (the embedded field's Milky Way glow, a painted texture; black for
 * a catalogue); any other sky, sr_sky_sample. */
void sr_sky_sample_diffuse(const sr_sky *sky, const double dir[3], float rgb[3]);
/* sr_sky_sample_diffuse for the n directions dir[k] whose want[k] is set
 * (rgb[k] of the others left as they are), bit for bit, faster. */
void sr_sky_sample_diffuse_batch(const sr_sky *sky, int n, const double (*dir)[3], const unsigned char *want,
                                 float (*rgb)[3]);
/* Catalogue stars carry no colour: as light they are blackbodies at this
 * temperature (K), whose colour is near the sRGB white (D65, 6504 K). */
#define SR_CATALOGUE_STAR_T 6500.0
/* The stars a render draws as points (0 for a sky that has none), and star
 * i: its unit direction, its blackbody temperature (K) and its brightness at
 * rest (the display peak its magnitude gives, 1.2 at magnitude 1). */
size_t sr_sky_star_count(const sr_sky *sky);
/* A number no other sky this process builds shares (what a cache of a sky's
 * star images is keyed by: an address can be reused once a sky is freed). */
uint64_t sr_sky_serial(const sr_sky *sky);
void sr_sky_star_at(const sr_sky *sky, size_t i, double dir[3], double *temperature, double *brightness);

/* ------------------------------------------------------------ point stars
 * A star is a point: its images are where the deflection, inverted, sends
 * rays to it, each half-turn one more (src/core/stars.c; docs/physics.md,
 * "Light with a spectrum"). */

typedef struct {
    double x, y;                /* where it is drawn: pixels of the full image (sr_camera_direction's convention) */
    double direction[3];        /* toward it, in the camera's frame */
    double static_direction[3]; /* the same light as the static observer at the eye sees it */
    double swept;               /* rad: the angle its light swept around the hole */
    double magnification;       /* |mu|: the image's solid angle in the camera's frame over its source's on the
                                   sky, sin beta / |sin swept dswept/dbeta| / D^2, |sin swept| clamped below by
                                   SR_STAR_SIN_CAUSTIC near the caustics (the star on the eye's axis) */
    double shift;               /* s = nu_eye / nu_emit (sr_sky_shift) */
    int order;                  /* floor(swept / pi) */
    int in_front;               /* in front of the camera (x, y are meaningless otherwise) */
} sr_star_image;

#define SR_STAR_MAX_IMAGES 6
#define SR_STAR_SIN_CAUSTIC 2e-3
/* The images of a star at unit direction star (from the hole, in its axes)
 * that the scene's eye (cam) sees, found in the observer's table t (the
 * eye's position's; sr_table_build): orders 0 to 5, those the table
 * resolves. Returns how many. Bolometrically an image's flux is s^4 |mu|
 * times the star's at rest at infinity; its light a blackbody at s T. */
struct sr_table;
int sr_star_images(const sr_scene *s, const sr_camera *cam, const struct sr_table *t, const double star[3],
                   sr_star_image out[SR_STAR_MAX_IMAGES]);
/* A render keeps the star rays of the eye positions it drew from (every
 * star's images found through the table, which no camera changes), for the
 * next renders from there: at most this many bytes for skies of at most
 * n_stars stars with `renders` renders in flight (each may still hold rays
 * no longer kept). */
double sr_star_rays_bound(size_t n_stars, int renders);

/* ---------------------------------------------------------------- render */

struct sr_table_cache;

typedef struct {
    int (*progress)(void *ctx, double fraction); /* nonzero return: cancel */
    void *ctx;
    const volatile int *cancel; /* optional flag, polled per row and per traced pixel */
    int threads;                /* 0: OpenMP default */
    /* Mode table: where deflection tables are kept between renders (shared
     * by concurrent renders; see sr_table_cache_new). NULL: each render
     * builds its own table and frees it. */
    struct sr_table_cache *tables;
    /* 1: draw no legend. A caller that renders an image in pieces (row
     * bands as crops) draws the legend once, over the whole, with
     * sr_render_legend and the pieces' stats: a legend lists what the whole
     * image shows, which no piece alone knows. */
    int skip_legend;
} sr_render_control;

typedef struct {
    long rays;  /* rays traced by this render: per sample (direct), or to build the table (table) */
    long steps; /* their steps */
    /* fates of the samples (width x height x samples^2), whichever mode found them */
    long escaped, captured, failed, undecided, max_steps;
    long samples;
    sr_mode mode;            /* the mode that rendered */
    const char *mode_reason; /* why a table scene rendered direct (static text), or NULL */
    double table_error;      /* mode table: the table's error estimate (rad, see sr_table_info); else NaN */
    double disk_error;       /* mode table with a disk: the disk's estimate (sr_table_info.disk_error); else NaN */
    long table_nodes;        /* mode table: nodes in the table (0: none was needed) */
    double error_estimate;   /* the largest error_estimate (rad) of the samples' rays, traced or looked up; NaN: none */
    int table_cached;        /* mode table: 1 if the table came from the cache, not built */
    uint64_t orders;         /* output order: bit k, some sample has order k (63: 63 or more) */
    uint64_t reasons;        /* output status: bit k, some pixel shows sr_ray_reason k */
} sr_render_stats;

/* Renders scene into rgb8 (width*height*3 bytes, rows top first; with a
 * crop, crop.width*crop.height*3: see sr_scene_window). */
sr_status sr_render(const sr_scene *scene, const sr_sky *sky, uint8_t *rgb8,
                    const sr_render_control *ctl, sr_render_stats *stats,
                    sr_error *err);

/* Draws the legend of scene's output (order: the orders present; status:
 * the reasons present; the diagnostics: their fixed scale; image: none)
 * into rgb8, which holds the window sr_scene_window gives: what sr_render
 * draws at its end unless skip_legend. orders and reasons: the union of the
 * pieces' sr_render_stats. */
/* Adds render s's counts into sum (pieces of one image, frames of one
 * film): rays, steps and fates summed, orders and reasons joined, the mode
 * and the table's figures from the last piece that had a table. */
void sr_render_stats_add(sr_render_stats *sum, const sr_render_stats *s);
void sr_render_legend(const sr_scene *scene, uint64_t orders, uint64_t reasons, uint8_t *rgb8);

/* The colour output "order" gives order k (sRGB bytes); k >= SR_ORDER_COLOURS
 * share the last colour. Black is the shadow, magenta a failed ray. */
#define SR_ORDER_COLOURS 12
void sr_order_colour(int order, uint8_t rgb[3]);

/* Diagnostic outputs steps, hamiltonian and error: a banded log scale from
 * lo to hi with m bands per decade, n = m log10(hi / lo) bands in all. Band
 * k (0 <= k < n) holds values v in [lo 10^(k/m), lo 10^((k+1)/m)); v < lo
 * clamps to band 0 (0 steps, |H| = 0, an exact sky point), v >= hi to band
 * n - 1. The pixel shows band k's colour, sr_diag_band_colour(k, n); the
 * legend bar (bottom left) shows the n bands in order, each decade's first
 * band labelled with log10 of its lower edge. Captured and undecided pixels
 * are black; a failed or max-steps pixel whose value is not finite is
 * magenta; in output error, a pixel with a sample that has no sky point to
 * compare (the method failed or ran out of steps, or `exact` is undecided)
 * is grey {128, 128, 128}, and an escaped ray that `exact` captures counts
 * as error pi. Steps and |H| of failed and max-steps rays are shown. */
#define SR_DIAG_STEPS_LO 1.0    /* steps: 1 .. 1e6, 10 bands per decade */
#define SR_DIAG_STEPS_HI 1e6
#define SR_DIAG_STEPS_PER_DECADE 10
#define SR_DIAG_H_LO 1e-16      /* |H|: 1e-16 .. 1, 2 bands per decade */
#define SR_DIAG_H_HI 1.0
#define SR_DIAG_H_PER_DECADE 2
#define SR_DIAG_ERROR_LO 1e-16  /* error: 1e-16 .. 1 rad, 2 bands per decade */
#define SR_DIAG_ERROR_HI 1.0
#define SR_DIAG_ERROR_PER_DECADE 2
/* Band k of n's colour (sRGB bytes): a blue-to-red ramp sampled at the band's
 * centre, (k + 0.5) / n; never black, grey or magenta. */
void sr_diag_band_colour(int k, int n, uint8_t rgb[3]);

/* Output status: a pixel's colour is its ray's reason's (the worst sample's:
 * failed > max-steps > undecided > captured > escaped, ties by the larger
 * reason code). The legend shows a swatch per reason present with its
 * sr_ray_reason code written on it: 1 sky (blue), 2 tail (light blue),
 * 3 photon-sphere (black), 4 horizon, 5 pole, 6 step-too-large,
 * 7 non-finite, 8 no-convergence, 9 step-underflow (warm colours),
 * 10 knife-edge (dark grey), 11 step-limit (white), 12 inaccurate (yellow). */
void sr_status_colour(sr_ray_reason reason, uint8_t rgb[3]);

/* ------------------------------------------------------ deflection table
 *
 * For a static observer and a sky sphere centred on the hole, where a ray
 * lands depends on one number: beta, the angle between its direction and the
 * direction to the hole. Rays with beta < beta_c (the shadow's edge) fall in;
 * the others sweep an in-plane angle swept(beta) that grows like
 * -ln(beta - beta_c) at the edge. A table holds swept(beta) traced with the
 * scene's own integrator, step and tau in one orbit plane (so an rk4 table
 * shows rk4's error), on nodes uniform in u = ln tan((beta - beta_c)/2),
 * refined where the interpolation error measured at a traced mid-point is
 * above the tolerance. A pixel is then a lookup and a rotation within its own
 * orbit plane: no tracing, no allocation. docs/table.md has the details.
 *
 * Error unit: the tracer issue's accuracy bar is 1e-8 max(1, 1e-5/delta) rad
 * (delta = b/b_c - 1), because near b_c double precision amplifies every
 * error by about 1/delta. Table errors are measured in the same shape:
 * |error| / max(1, 1e-5/|delta|), i.e. radians for rays with delta >= 1e-5. */

/* beta_c (rad): the angle from the direction to the hole below which rays
 * from a static observer at r0 are captured: sin beta_c = b_c sqrt(1 - rg/r0) / r0,
 * beta_c < 90 deg outside the photon sphere, > 90 deg inside it. 0 when rg = 0. */
double sr_critical_angle(double rg, double r0);

/* The shadow's edge for a sky sphere at R (rad, from the direction to the
 * hole): the angle below which rays from a static observer at r0 never
 * reach the sky. beta_c, except for an eye inside the photon sphere with the
 * sky sphere below it too (r0 < R < 1.5 rg): an outgoing ray with b > b_c
 * turns back at an apoapsis below 1.5 rg, but reaches the sky first when
 * that apoapsis is at or above R, i.e. when b <= R / sqrt(1 - rg/R); the edge
 * is then the ray grazing the sky, sin beta = (R/r0) sqrt((1 - rg/r0)/(1 -
 * rg/R)), beta > 90 deg, short of beta_c. The table is built about this edge. */
double sr_edge_angle(double rg, double r0, double R);

/* Everything a table depends on, and nothing else (the cache key). */
typedef struct {
    double rg, observer_r, sky_radius;
    sr_integration integrator; /* frame must be planar */
    double tolerance;          /* table_tolerance (rad, in the unit above) */
    /* A disk's crossings (disk 0: none): where rays cross z = 0 near the
     * annulus [disk_inner, disk_outer], on both sides of the shadow's edge. */
    int disk;
    double disk_inner, disk_outer;
} sr_table_spec;

void sr_table_spec_from_scene(const sr_scene *scene, sr_table_spec *spec);

typedef struct sr_table sr_table;

typedef struct {
    double error;     /* largest measured interpolation error over every interval
                         (in the unit above): |interpolant - traced ray| at the
                         interval's mid-point. Noise-limited tables (a coarse tau)
                         report the level they stopped at, which may exceed tolerance. */
    double tolerance; /* what was asked */
    double beta_c;    /* rad: the edge the table is built about (sr_edge_angle) */
    long nodes;       /* traced rays the table interpolates */
    long intervals;
    long rays;        /* rays traced to build it: nodes + mid-point checks */
    long steps;       /* their steps */
    size_t bytes;     /* memory it holds */
    /* With a disk (spec.disk): the largest measured error of a crossing's
     * radius (relative, in the bar's unit max(1, 1e-5/|delta|)), the nodes
     * on the capture side of the edge, and the patches of v(beta, psi). */
    double disk_error;
    long capture_nodes;
    long patches;
} sr_table_info;

/* Builds a table (threads: as sr_render_control). rg = 0 gives an empty
 * table that answers straight lines without tracing anything. Errors name
 * the field (integrator.frame must be planar, table_tolerance > 0, ...). */
sr_status sr_table_build(const sr_table_spec *spec, int threads, sr_table **out, sr_error *err);
void sr_table_free(sr_table *t); /* NULL is a no-op */
void sr_table_get_info(const sr_table *t, sr_table_info *info);
const sr_table_spec *sr_table_get_spec(const sr_table *t);

/* The ray from position (|position| = the table's observer_r) along
 * direction, as the table answers it: status, reason, sky, swept, b, delta
 * filled; steps and evaluations 0 (nothing traced); h_max, h_final, r_min NaN;
 * with a disk (spec.disk), the crossings too (a radius NaN where the table
 * keeps none: the ray is nowhere near the annulus there). Returns 0, or -1
 * when the table cannot answer this ray's crossings (trace it instead).
 * Never allocates. */
int sr_table_ray(const sr_table *t, const double position[3], const double direction[3], sr_ray_result *out);

/* A cache of tables: thread-safe (one mutex), bounded (tables it holds take
 * at most max_bytes; the least recently used go first), keyed by the whole
 * sr_table_spec. Concurrent requests for one missing table build it once. */
typedef struct sr_table_cache sr_table_cache;

typedef struct {
    long lookups, hits, builds, evictions;
    long tables;  /* held now */
    size_t bytes; /* held now */
} sr_table_cache_stats;

sr_table_cache *sr_table_cache_new(size_t max_bytes); /* NULL on allocation failure */
/* Frees the cache and every table it holds. Call it after every acquired
 * table has been released. NULL is a no-op. */
void sr_table_cache_free(sr_table_cache *cache);
void sr_table_cache_get_stats(sr_table_cache *cache, sr_table_cache_stats *out);

/* The table for spec: from the cache (cache may be NULL: always built), or
 * built with threads. *built (if not NULL) says which. Every successful
 * acquire is paired with one sr_table_release(cache, table). */
sr_status sr_table_acquire(sr_table_cache *cache, const sr_table_spec *spec, int threads,
                           const sr_table **table, int *built, sr_error *err);
void sr_table_release(sr_table_cache *cache, const sr_table *table);

/* ------------------------------------------------------------ the ladder
 * The paper's Fig. 10: frames zoomed e^pi closer to the critical curve per
 * rung, so rung k is centred on the band of order k (each extra half-turn
 * around the photon sphere shrinks an image by about e^pi). */

typedef struct {
    int rung;
    double epsilon;      /* rad: the aim point's angle outside the shadow edge */
    double fov;          /* deg */
    double centre_order; /* exact swept / 180 deg at the aim point */
} sr_ladder_rung;

/* Rung k of the ladder for base (observer, sky, integrator, mode, output,
 * image size and camera.up kept): the camera aims beta_c + epsilon_k from the
 * hole, to the right as seen by a camera looking at the hole with base's up,
 * epsilon_k = epsilon_0 e^(-pi k), with epsilon_0 set by the
 * exact swept angle so that deep rungs are centred on order k + 1/2; the
 * horizontal fov spans 2.5 epsilon_k, so the shadow edge sits near the left
 * border. Requires rg > 0 and 0 <= k <= SR_LADDER_MAX_RUNG. */
#define SR_LADDER_MAX_RUNG 9
sr_status sr_ladder_scene(const sr_scene *base, int k, sr_scene *out, sr_ladder_rung *rung, sr_error *err);
/* The same framing at a fractional rung x in [0, SR_LADDER_MAX_RUNG] (a
 * zoom film's frames lie between rungs). */
sr_status sr_ladder_scene_at(const sr_scene *base, double x, sr_scene *out, sr_ladder_rung *rung, sr_error *err);
/* A zoom from rung `from` to rung `to` at fraction f in [0, 1]: framed as
 * the ladder, on aim points a geometric step apart from the one whose exact
 * swept angle is (from + 1/2) pi to the one at (to + 1/2) pi, so a zoom of
 * two rungs ends on the same sky it began with, one turn deeper. */
sr_status sr_zoom_scene(const sr_scene *base, double from, double to, double f, sr_scene *out, sr_error *err);

/* ------------------------------------------------------------ films
 * A film is a scene whose animation fields say how its frames follow
 * (src/core/film.c); each frame is a still scene, rendered as any other. */

/* 1 if s asks for a still: its animation fields are the defaults. */
int sr_scene_is_still(const sr_scene *s);
/* The rules a film adds to sr_scene_validate's (from_rung + rungs within
 * the ladder, rungs even so the zoom loops, to_r between rg and observer.r,
 * ...), each a 422 naming its animation field. */
sr_status sr_film_validate(const sr_scene *film, sr_error *err);
/* Frame k (0 <= k < animation.frames) of film as a still scene. */
sr_status sr_film_frame(const sr_scene *film, int k, sr_scene *frame, sr_error *err);

#endif
