/* stars.c — stars as points of light: where a star's images lie (the
 * deflection table inverted for each half-turn), how much lensing and the
 * eye's motion magnify them (|mu|, the image's solid angle in the camera's
 * frame over its source's), how they are shifted (s), and their light
 * spread over about a pixel of the image, screened over the rows the render
 * loop has drawn. Owns one piece of state: the star rays of the last few
 * eye positions (the deflection table inverted for every star, which no
 * camera changes), kept between renders and shared by them, behind a
 * mutex; allocates once per render (the window's star images), never per
 * pixel. docs/physics.md, "Light with a spectrum".
 */
#include <math.h>
#include <omp.h>
#include <pthread.h>
#include <stdlib.h>
#include <string.h>
#ifdef __SSE2__
#include <emmintrin.h>
#endif

#include "stars.h"
#include "table.h"

static const double PI = 3.14159265358979323846;

/* The point's spread: a Gaussian of STAR_SIGMA pixels, cut at STAR_REACH
 * pixels from its centre pixel and normalised over that footprint, so the
 * light a point deposits is exactly its flux. */
#define STAR_SIGMA 0.5
#define STAR_REACH 2
/* Half-turns k of the images drawn: swept = alpha + 2 pi k and 2 pi - alpha
 * + 2 pi k for k < STAR_TURNS (orders 0-5); the next are far below 1e-4 of
 * the direct image's flux. */
#define STAR_TURNS 3

static double dot3(const double a[3], const double b[3])
{
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

/* What of a star's image the eye's position alone decides, not its camera
 * or its motion: the static-frame direction it is seen along, |mu| before
 * aberration, its swept angle and its order. */
typedef struct {
    double static_direction[3];
    double mu, swept;
    int order;
    unsigned char hidden; /* behind an opaque disk (the kept rays' key names the disk) */
} star_ray;

/* A star's images seen from the unit position e1, through table t. Returns how many. */
static int star_rays(const sr_table *t, const double e1[3], const double star[3],
                     star_ray out[SR_STAR_MAX_IMAGES])
{
    double w[3];
    /* the orbit plane of e1 and the star: w across e1, toward the star */
    const double ca = dot3(e1, star);
    for (int k = 0; k < 3; k++)
        w[k] = star[k] - ca * e1[k];
    double sa = sqrt(dot3(w, w));
    if (!(sa > 1e-300)) { /* on the eye's axis: any plane through it */
        const double ax[3] = {fabs(e1[0]) < 0.9 ? 1.0 : 0.0, fabs(e1[0]) < 0.9 ? 0.0 : 1.0, 0.0};
        const double c = dot3(ax, e1);
        for (int k = 0; k < 3; k++)
            w[k] = ax[k] - c * e1[k];
        sa = sqrt(dot3(w, w));
    }
    for (int k = 0; k < 3; k++)
        w[k] /= sa;
    const double alpha = atan2(sa, ca);
    int n = 0;
    for (int turn = 0; turn < STAR_TURNS; turn++)
        for (int side = 1; side >= -1; side -= 2) {
            const double target = side > 0 ? alpha + 2 * PI * turn : 2 * PI - alpha + 2 * PI * turn;
            double beta, swept, slope;
            if (sr_table_beta_for_swept(t, target, &beta) != 0 ||
                sr_table_swept_slope(t, beta, &swept, &slope) != 0)
                continue;
            star_ray *ray = &out[n++];
            const double cb = cos(beta), sb = sin(beta);
            for (int k = 0; k < 3; k++)
                ray->static_direction[k] = -cb * e1[k] + sb * side * w[k];
            /* dOmega_eye / dOmega_sky = sin beta dbeta / (sin swept dswept), near the axis
             * (the Einstein ring's caustic) no smaller than SR_STAR_SIN_CAUSTIC */
            ray->mu = sb / (fmax(fabs(sin(swept)), SR_STAR_SIN_CAUSTIC) * fabs(slope));
            ray->order = (int)floor(target / PI);
            ray->swept = swept;
        }
    return n;
}

/* The image of ray that the scene's camera sees: aberrated by its motion,
 * its magnification and shift, where it lands. */
static void star_view(const sr_scene *s, const sr_camera *cam, const star_ray *ray, sr_star_image *im)
{
    const double minus_v[3] = {-cam->velocity[0], -cam->velocity[1], -cam->velocity[2]};
    memcpy(im->static_direction, ray->static_direction, sizeof im->static_direction);
    double D = 1.0;
    if (cam->moving)
        D = 1.0 / sr_aberrate(minus_v, im->static_direction, im->direction);
    else
        memcpy(im->direction, im->static_direction, sizeof im->direction);
    im->magnification = ray->mu / (D * D); /* aberration: dOmega' = dOmega / D^2 */
    im->shift = sr_sky_shift(s->rg, s->observer.r, s->sky.radius, D);
    im->order = ray->order;
    im->swept = ray->swept;
    const double f = dot3(im->direction, cam->forward), aspect = (double)cam->height / cam->width;
    im->in_front = f > 0;
    const double a = dot3(im->direction, cam->right) / f, b = dot3(im->direction, cam->up) / f;
    im->x = 0.5 * cam->width * (a / cam->tan_half_fov + 1.0);
    im->y = 0.5 * cam->height * (1.0 - b / (cam->tan_half_fov * aspect));
}

int sr_star_images(const sr_scene *s, const sr_camera *cam, const struct sr_table *t, const double star[3],
                   sr_star_image out[SR_STAR_MAX_IMAGES])
{
    double e1[3];
    for (int k = 0; k < 3; k++)
        e1[k] = cam->position[k] / s->observer.r;
    star_ray rays[SR_STAR_MAX_IMAGES];
    const int n = star_rays(t, e1, star, rays);
    for (int q = 0; q < n; q++)
        star_view(s, cam, &rays[q], &out[q]);
    return n;
}

/* Hidden behind the scene's opaque disk: the ray from the eye (unit
 * position e1) along static direction dir that sweeps swept meets the
 * annulus before the sky. */
static int behind_the_disk(const sr_scene *s, const sr_camera *cam, const sr_table *t, const double e1[3],
                           const double dir[3], double swept)
{
    sr_crossing x[SR_MAX_CROSSINGS];
    double b;
    int n = sr_table_crossings(t, e1, dir, SR_RAY_ESCAPED, swept, x, &b);
    if (n < 0) { /* the table cannot say: trace it */
        sr_ray_setup su;
        sr_ray_setup_from_scene(s, cam, &su);
        memcpy(su.direction, dir, sizeof su.direction);
        sr_ray_result res;
        if (sr_trace_ray(&s->integrator, &su, &res, NULL, NULL, NULL) != SR_OK)
            return 0;
        n = res.n_crossings;
        memcpy(x, res.crossing, (size_t)n * sizeof *x);
    }
    for (int k = 0; k < n; k++)
        if (x[k].r >= s->disk.inner && x[k].r <= s->disk.outer)
            return 1;
    return 0;
}

/* ------------------------------------------------------------ the eye's star rays, kept */

/* A sky's star rays from one eye position: what every render from there
 * shares, whatever its camera (a turn, a zoom, a resize) or motion. Kept in
 * a few slots, least recently used replaced; refs counts the slot and each
 * render holding it, the last one out frees it. */
#define STAR_MEMO_SLOTS 2

/* What the kept rays depend on: the table, the sky, the eye's position, and
 * where an opaque disk hides them (its annulus, and the integration that
 * traces what the table cannot answer); zeros there without one. */
typedef struct {
    uint64_t table, sky; /* sr_table_serial, sr_sky_serial */
    double e1[3];
    int opaque;
    double inner, outer;
    sr_integration integration;
} memo_key;

static memo_key key_of(const sr_scene *s, const sr_table *t, const sr_sky *sky, const double e1[3])
{
    memo_key k = {.table = sr_table_serial(t), .sky = sr_sky_serial(sky), .e1 = {e1[0], e1[1], e1[2]}};
    if (s->disk.kind != SR_DISK_NONE && s->disk.opacity == SR_OPACITY_OPAQUE) {
        k.opaque = 1;
        k.inner = s->disk.inner;
        k.outer = s->disk.outer;
        k.integration = s->integrator;
    }
    return k;
}

static int same_key(const memo_key *a, const memo_key *b)
{
    const sr_integration *p = &a->integration, *q = &b->integration;
    return a->table == b->table && a->sky == b->sky && a->e1[0] == b->e1[0] && a->e1[1] == b->e1[1] &&
           a->e1[2] == b->e1[2] && a->opaque == b->opaque && a->inner == b->inner && a->outer == b->outer &&
           p->method == q->method && p->frame == q->frame && p->step == q->step && p->tau == q->tau &&
           p->tolerance == q->tolerance && p->iteration_tolerance == q->iteration_tolerance &&
           p->max_iterations == q->max_iterations && p->max_steps == q->max_steps;
}

typedef struct {
    memo_key key;
    size_t n_stars;
    unsigned char *count; /* per star */
    double *luminance;    /* per star: Y(T) of its temperature at rest */
    star_ray *ray;        /* n_stars x SR_STAR_MAX_IMAGES */
    int refs;
    uint64_t used;
} star_memo;

/* One sky's rays of n stars: its images, their count, the stars' luminance at rest. */
static double memo_bytes(size_t n)
{
    return sizeof(star_memo) + (double)n * (SR_STAR_MAX_IMAGES * sizeof(star_ray) + 1 + sizeof(double));
}

double sr_star_rays_bound(size_t n_stars, int renders)
{
    return (STAR_MEMO_SLOTS + (renders > 0 ? renders : 0)) * memo_bytes(n_stars);
}

static pthread_mutex_t memo_lock = PTHREAD_MUTEX_INITIALIZER;
static star_memo *memo_slot[STAR_MEMO_SLOTS];
static uint64_t memo_clock;

static void memo_free(star_memo *m)
{
    if (!m)
        return;
    free(m->count);
    free(m->luminance);
    free(m->ray);
    free(m);
}

static void memo_release(star_memo *m)
{
    if (!m)
        return;
    pthread_mutex_lock(&memo_lock);
    const int last = --m->refs == 0;
    pthread_mutex_unlock(&memo_lock);
    if (last)
        memo_free(m);
}

/* The slot holding key's rays, taken for the caller (one more ref, touched); NULL if none. Lock held. */
static star_memo *kept_locked(const memo_key *key)
{
    for (int k = 0; k < STAR_MEMO_SLOTS; k++)
        if (memo_slot[k] && same_key(&memo_slot[k]->key, key)) {
            star_memo *m = memo_slot[k];
            m->refs++;
            m->used = ++memo_clock;
            return m;
        }
    return NULL;
}

/* Every star's rays for key: the scene's eye (cam) seeing sky through t. NULL: out of memory. */
static star_memo *memo_build(const memo_key *key, const sr_scene *s, const sr_camera *cam, const sr_table *t,
                             const sr_sky *sky, int threads)
{
    const size_t n = sr_sky_star_count(sky);
    star_memo *m = calloc(1, sizeof *m);
    if (!m)
        return NULL;
    m->key = *key;
    m->n_stars = n;
    m->count = malloc(n);
    m->luminance = malloc(n * sizeof *m->luminance);
    m->ray = malloc(n * SR_STAR_MAX_IMAGES * sizeof *m->ray);
    if (!m->count || !m->luminance || !m->ray) {
        memo_free(m);
        return NULL;
    }
    const sr_colour_table *colours = sr_colour_table_get();
#pragma omp parallel for schedule(dynamic, 256) num_threads(threads)
    for (size_t i = 0; i < n; i++) {
        double dir[3], T, brightness;
        sr_sky_star_at(sky, i, dir, &T, &brightness);
        star_ray *rays = &m->ray[i * SR_STAR_MAX_IMAGES];
        m->count[i] = (unsigned char)star_rays(t, key->e1, dir, rays);
        for (int q = 0; q < m->count[i]; q++)
            rays[q].hidden =
                key->opaque && behind_the_disk(s, cam, t, key->e1, rays[q].static_direction, rays[q].swept);
        m->luminance[i] = sr_colour_luminance(colours, T);
    }
    return m;
}

/* The slot's memo for the scene's eye (cam) seeing sky through t, or one
 * built now (and kept, the least recently used slot given up). NULL: out of memory. */
static star_memo *memo_acquire(const sr_scene *s, const sr_camera *cam, const sr_table *t, const sr_sky *sky,
                               const double e1[3], int threads)
{
    const memo_key key = key_of(s, t, sky, e1);
    pthread_mutex_lock(&memo_lock);
    star_memo *m = kept_locked(&key);
    pthread_mutex_unlock(&memo_lock);
    if (m)
        return m;
    if (!(m = memo_build(&key, s, cam, t, sky, threads)))
        return NULL;

    pthread_mutex_lock(&memo_lock);
    star_memo *kept = kept_locked(&key); /* another render built it meanwhile: use that one */
    if (kept) {
        pthread_mutex_unlock(&memo_lock);
        memo_free(m);
        return kept;
    }
    int victim = 0;
    for (int k = 1; k < STAR_MEMO_SLOTS; k++)
        if (memo_slot[victim] && (!memo_slot[k] || memo_slot[k]->used < memo_slot[victim]->used))
            victim = k;
    star_memo *old = memo_slot[victim];
    const int old_last = old && --old->refs == 0;
    m->refs = 2; /* the slot's and the caller's */
    m->used = ++memo_clock;
    memo_slot[victim] = m;
    pthread_mutex_unlock(&memo_lock);
    if (old_last)
        memo_free(old);
    return m;
}

/* ------------------------------------------------------------ drawing */

/* The footprint's weights along one axis for a point at c (pixels): the
 * Gaussian at the centres of pixels floor(c) - REACH .. + REACH, and their
 * sum. Two exps, not one a pixel: from x_k to x_k + 1 the Gaussian
 * e^(-a x^2) gains e^(-a (2 x_k + 1)), a ratio that itself gains e^(-2a)
 * each pixel (the weights agree with one exp each to a few ulps). */
static double axis_weights(double c, double wts[2 * STAR_REACH + 1])
{
    const double a = 1.0 / (2 * STAR_SIGMA * STAR_SIGMA), x0 = (int)floor(c) - STAR_REACH + 0.5 - c;
    const double step = exp(-2 * a); /* a constant: the compiler folds it */
    double w = exp(-a * x0 * x0), ratio = exp(-a * (2 * x0 + 1)), sum = 0;
    for (int k = 0; k <= 2 * STAR_REACH; k++) {
        wts[k] = w;
        sum += w;
        w *= ratio;
        ratio *= step;
    }
    return sum;
}

/* The sine of the widest angle from the camera's forward at which a point
 * can still touch the image: its corner, pushed out by the footprint's
 * reach and one pixel more (what the drawing's window test allows). */
static double view_sine(const sr_camera *cam)
{
    const double t = cam->tan_half_fov, aspect = (double)cam->height / cam->width;
    const double m = (STAR_REACH + 2) * 2.0 * t / cam->width; /* pixels to the tangent plane */
    const double a = t + m, b = t * aspect + m;
    return sin(atan(sqrt(a * a + b * b)));
}

/* A static eye sees every image of a star on one great circle: the plane
 * of the eye's radial e1 and the star's direction (the ray's orbit plane).
 * If the camera's forward lies farther from that circle than the view's
 * widest angle, no image can land in the frame, and the table need not be
 * inverted for it (a zoomed view keeps a sliver of the sky's stars). A
 * star on the axis lies on every such circle: kept. (A moving eye's
 * aberration bends the circle: it keeps every star.) */
static int misses_the_view(const sr_camera *cam, const double e1[3], const double star[3], double sin_view)
{
    double n[3] = {e1[1] * star[2] - e1[2] * star[1], e1[2] * star[0] - e1[0] * star[2],
                   e1[0] * star[1] - e1[1] * star[0]};
    const double len = sqrt(dot3(n, n));
    if (!(len > 1e-9))
        return 0;
    return fabs(dot3(cam->forward, n)) > sin_view * len * (1.0 + 1e-9);
}

sr_status stars_prepare(const sr_scene *s, const sr_sky *sky, const sr_camera *cam, const sr_table *t,
                        int threads, star_field *field, sr_error *err)
{
    memset(field, 0, sizeof *field);
    const size_t n_stars = sr_sky_star_count(sky);
    if (n_stars == 0 || !t)
        return SR_OK;
    int x0, y0, cw, ch;
    sr_scene_window(s, &x0, &y0, &cw, &ch);
    field->x0 = x0, field->y0 = y0, field->cw = cw, field->ch = ch;
    /* each star's images in its own slots, so the order (star by star) never
     * depends on the threads; then a stable counting sort by row */
    star_splat *staged = malloc(n_stars * SR_STAR_MAX_IMAGES * sizeof *staged);
    unsigned char *used = calloc(n_stars, 1);
    const int off = STAR_REACH + 2, buckets = ch + 2 * off + 1; /* rows -off .. ch + off */
    long *count = calloc((size_t)buckets + 1, sizeof *count);
    field->row_start = malloc(((size_t)ch + 1) * sizeof *field->row_start);
    field->scratch = calloc((size_t)threads * (size_t)cw * 3, sizeof *field->scratch);
    field->threads = threads;
    if (!staged || !used || !count || !field->row_start || !field->scratch) {
        free(staged);
        free(used);
        free(count);
        stars_free(field);
        return sr_fail(err, SR_ERR_MEMORY, "sky.kind", "out of memory for the point stars");
    }
    const sr_colour_table *colours = sr_colour_table_get();
    const double gain = STAR_GAIN * exp2(s->camera.exposure);
    double e1[3];
    for (int k = 0; k < 3; k++)
        e1[k] = cam->position[k] / s->observer.r;
    const double sin_view = view_sine(cam);
    star_memo *memo = memo_acquire(s, cam, t, sky, e1, threads);
    if (!memo) {
        free(staged);
        free(used);
        free(count);
        stars_free(field);
        return sr_fail(err, SR_ERR_MEMORY, "sky.kind", "out of memory for the point stars");
    }
#pragma omp parallel for schedule(dynamic, 256) num_threads(threads)
    for (size_t i = 0; i < n_stars; i++) {
        double dir[3], T, brightness;
        sr_sky_star_at(sky, i, dir, &T, &brightness);
        if (!cam->moving && misses_the_view(cam, e1, dir, sin_view))
            continue;
        sr_blackbody_parts colour;
        double colour_shift = NAN; /* the shift colour is for: a static eye's images share one */
        for (int q = 0; q < memo->count[i]; q++) {
            const star_ray *ray = &memo->ray[i * SR_STAR_MAX_IMAGES + q];
            if (ray->hidden)
                continue;
            sr_star_image im;
            star_view(s, cam, ray, &im);
            const sr_star_image *p = &im;
            if (!p->in_front || !(p->x > x0 - STAR_REACH - 1 && p->x < x0 + cw + STAR_REACH + 1 &&
                                  p->y > y0 - STAR_REACH - 1 && p->y < y0 + ch + STAR_REACH + 1))
                continue;
            star_splat *sp = &staged[i * SR_STAR_MAX_IMAGES + used[i]++];
            sp->col0 = (int)floor(p->x) - STAR_REACH;
            sp->top = (int)floor(p->y) - STAR_REACH;
            sp->row = (int)floor(p->y) - y0;
            double wx[2 * STAR_REACH + 1], wy[2 * STAR_REACH + 1], rgb[3];
            const double sx = axis_weights(p->x, wx), sy = axis_weights(p->y, wy);
            for (int k = 0; k <= 2 * STAR_REACH; k++) {
                sp->wx[k] = (float)(wx[k] / sx);
                sp->wy[k] = (float)(wy[k] / sy);
            }
            /* a blackbody at s T, its luminance at rest brightness x gain, times |mu| */
            if (!(p->shift == colour_shift)) {
                sr_colour_blackbody_parts(colours, p->shift * T, &colour);
                colour_shift = p->shift;
            }
            sr_colour_blackbody_scaled(&colour, gain * brightness * p->magnification / memo->luminance[i], rgb);
            for (int k = 0; k < 3; k++)
                sp->rgb[k] = (float)rgb[k];
        }
    }
    memo_release(memo);
    long n = 0;
    for (size_t i = 0; i < n_stars; i++)
        for (int q = 0; q < used[i]; q++) {
            count[staged[i * SR_STAR_MAX_IMAGES + q].row + off + 1]++;
            n++;
        }
    for (int b = 0; b < buckets; b++)
        count[b + 1] += count[b];
    for (int r = 0; r <= ch; r++)
        field->row_start[r] = count[r + off];
    field->splat = malloc((n ? (size_t)n : 1) * sizeof *field->splat);
    if (!field->splat) {
        free(staged);
        free(used);
        free(count);
        stars_free(field);
        return sr_fail(err, SR_ERR_MEMORY, "sky.kind", "out of memory for the point stars");
    }
    for (size_t i = 0; i < n_stars; i++)
        for (int q = 0; q < used[i]; q++) {
            const star_splat *sp = &staged[i * SR_STAR_MAX_IMAGES + q];
            field->splat[count[sp->row + off]++] = *sp;
        }
    field->n = n;
    free(staged);
    free(used);
    free(count);
    return SR_OK;
}

#if defined(__SSE2__) && STAR_REACH == 2
/* A footprint's row of light, wholly inside the row with a float to spare:
 * its 5 pixels x 3 channels are 15 floats in a row, added four at a time.
 * Each lane is the scalar loop's (wx[k] wy) rgb[ch], the sixteenth a zero. */
static void add_footprint_row(float *light, const star_splat *sp, float wy)
{
    const __m128 y = _mm_set1_ps(wy), wx = _mm_loadu_ps(sp->wx), wx4 = _mm_set1_ps(sp->wx[4]);
    const __m128 c = _mm_loadu_ps(sp->rgb); /* r g b, then wx[0], masked off where it would land */
    const __m128 first3 = _mm_castsi128_ps(_mm_set_epi32(0, -1, -1, -1));
    const __m128 w[4] = {_mm_mul_ps(_mm_shuffle_ps(wx, wx, _MM_SHUFFLE(1, 0, 0, 0)), y),
                         _mm_mul_ps(_mm_shuffle_ps(wx, wx, _MM_SHUFFLE(2, 2, 1, 1)), y),
                         _mm_mul_ps(_mm_shuffle_ps(wx, wx, _MM_SHUFFLE(3, 3, 3, 2)), y),
                         _mm_and_ps(_mm_mul_ps(wx4, y), first3)};
    const __m128 rgb[4] = {_mm_shuffle_ps(c, c, _MM_SHUFFLE(0, 2, 1, 0)), _mm_shuffle_ps(c, c, _MM_SHUFFLE(1, 0, 2, 1)),
                           _mm_shuffle_ps(c, c, _MM_SHUFFLE(2, 1, 0, 2)), _mm_and_ps(c, first3)};
    for (int q = 0; q < 4; q++)
        _mm_storeu_ps(light + 4 * q, _mm_add_ps(_mm_loadu_ps(light + 4 * q), _mm_mul_ps(w[q], rgb[q])));
}
#endif

void stars_row_light(const star_field *field, int j, float *light, int *lo, int *hi)
{
    const int cw = field->cw;
    *lo = cw, *hi = -1;
    for (int r = j - STAR_REACH; r <= j + STAR_REACH; r++) {
        /* the splats centred on window row r (those above or below the window sort before row 0 and after ch)
         */
        long a = r < 0 ? 0 : r >= field->ch ? field->row_start[field->ch] : field->row_start[r];
        long b = r < 0 ? field->row_start[0] : r >= field->ch ? field->n : field->row_start[r + 1];
        for (long q = a; q < b; q++) {
            const star_splat *sp = &field->splat[q];
            if (sp->row != r)
                continue;
            const int dy = field->y0 + j - sp->top;
            if (dy < 0 || dy > 2 * STAR_REACH)
                continue;
            const int px0 = sp->col0 - field->x0;
#if defined(__SSE2__) && STAR_REACH == 2
            if (px0 >= 0 && px0 + 2 * STAR_REACH + 1 < cw) {
                add_footprint_row(light + 3 * px0, sp, sp->wy[dy]);
                *lo = px0 < *lo ? px0 : *lo;
                *hi = px0 + 2 * STAR_REACH > *hi ? px0 + 2 * STAR_REACH : *hi;
                continue;
            }
#endif
            for (int k = 0; k <= 2 * STAR_REACH; k++) {
                const int i = px0 + k;
                if (i < 0 || i >= cw)
                    continue;
                const float wgt = sp->wx[k] * sp->wy[dy];
                for (int ch = 0; ch < 3; ch++)
                    light[3 * i + ch] += wgt * sp->rgb[ch];
                *lo = i < *lo ? i : *lo;
                *hi = i > *hi ? i : *hi;
            }
        }
    }
}

void stars_paint_row(const star_field *field, const sr_colour_table *colours, int j, uint8_t *row)
{
    if (field->n == 0)
        return;
    float *light = field->scratch + (size_t)(omp_get_thread_num() % field->threads) * (size_t)field->cw * 3;
    int lo, hi;
    stars_row_light(field, j, light, &lo, &hi);
    for (int i = lo; i <= hi; i++) { /* screened over what the row shows */
        const float *l = &light[3 * i];
        if (l[0] == 0 && l[1] == 0 && l[2] == 0)
            continue; /* no light: screening leaves every byte as it was (tone(0) = 0) */
        for (int ch = 0; ch < 3; ch++) {
            const double under = row[3 * i + ch] / 255.0, t = sr_tone(colours, light[3 * i + ch]);
            const double v = 1.0 - (1.0 - under) * (1.0 - t);
            row[3 * i + ch] = (uint8_t)(v >= 1 ? 255 : v <= 0 ? 0 : v * 255.0 + 0.5);
            light[3 * i + ch] = 0;
        }
    }
}

void stars_free(star_field *field)
{
    free(field->splat);
    free(field->row_start);
    free(field->scratch);
    memset(field, 0, sizeof *field);
}
