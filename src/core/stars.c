/* stars.c — stars as points of light: where a star's images lie (the
 * deflection table inverted for each half-turn), how much lensing and the
 * eye's motion magnify them (|mu|, the image's solid angle in the camera's
 * frame over its source's), how they are shifted (s), and their light
 * spread over about a pixel of the image, screened over the rows the render
 * loop has drawn. Owns no state; allocates once per render (the window's
 * star images), never per pixel. docs/physics.md, "Light with a spectrum".
 */
#include <math.h>
#include <omp.h>
#include <stdlib.h>
#include <string.h>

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

static double dot3(const double a[3], const double b[3]) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

int sr_star_images(const sr_scene *s, const sr_camera *cam, const struct sr_table *t, const double star[3],
                   sr_star_image out[SR_STAR_MAX_IMAGES])
{
    const double r0 = s->observer.r, minus_v[3] = {-cam->velocity[0], -cam->velocity[1], -cam->velocity[2]};
    double e1[3], w[3];
    for (int k = 0; k < 3; k++)
        e1[k] = cam->position[k] / r0;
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
    const double aspect = (double)cam->height / cam->width;
    int n = 0;
    for (int turn = 0; turn < STAR_TURNS; turn++)
        for (int side = 1; side >= -1; side -= 2) {
            const double target = side > 0 ? alpha + 2 * PI * turn : 2 * PI - alpha + 2 * PI * turn;
            double beta, swept, slope;
            if (sr_table_beta_for_swept(t, target, &beta) != 0 || sr_table_swept_slope(t, beta, &swept, &slope) != 0)
                continue;
            sr_star_image *im = &out[n++];
            const double cb = cos(beta), sb = sin(beta);
            for (int k = 0; k < 3; k++)
                im->static_direction[k] = -cb * e1[k] + sb * side * w[k];
            /* dOmega_eye / dOmega_sky = sin beta dbeta / (sin swept dswept), near the axis
             * (the Einstein ring's caustic) no smaller than SR_STAR_SIN_CAUSTIC */
            const double mu = sb / (fmax(fabs(sin(swept)), SR_STAR_SIN_CAUSTIC) * fabs(slope));
            double D = 1.0;
            if (cam->moving)
                D = 1.0 / sr_aberrate(minus_v, im->static_direction, im->direction);
            else
                memcpy(im->direction, im->static_direction, sizeof im->direction);
            im->magnification = mu / (D * D); /* aberration: dOmega' = dOmega / D^2 */
            im->shift = sr_sky_shift(s->rg, r0, s->sky.radius, D);
            im->order = (int)floor(target / PI);
            im->swept = swept;
            const double f = dot3(im->direction, cam->forward);
            im->in_front = f > 0;
            const double a = dot3(im->direction, cam->right) / f, b = dot3(im->direction, cam->up) / f;
            im->x = 0.5 * cam->width * (a / cam->tan_half_fov + 1.0);
            im->y = 0.5 * cam->height * (1.0 - b / (cam->tan_half_fov * aspect));
        }
    return n;
}

/* ------------------------------------------------------------ drawing */

/* The footprint's weights along one axis for a point at c (pixels): the
 * Gaussian at the centres of pixels floor(c) - REACH .. + REACH, and their sum. */
static double axis_weights(double c, double wts[2 * STAR_REACH + 1])
{
    const int p0 = (int)floor(c) - STAR_REACH;
    double sum = 0;
    for (int k = 0; k <= 2 * STAR_REACH; k++) {
        const double x = p0 + k + 0.5 - c;
        wts[k] = exp(-x * x / (2 * STAR_SIGMA * STAR_SIGMA));
        sum += wts[k];
    }
    return sum;
}

/* Hidden behind an opaque disk: a crossing inside the annulus before the sky. */
static int behind_the_disk(const sr_scene *s, const sr_camera *cam, const sr_table *t, const double e1[3],
                           const sr_star_image *im)
{
    if (s->disk.kind == SR_DISK_NONE || s->disk.opacity != SR_OPACITY_OPAQUE)
        return 0;
    sr_crossing x[SR_MAX_CROSSINGS];
    double b;
    int n = sr_table_crossings(t, e1, im->static_direction, SR_RAY_ESCAPED, im->swept, x, &b);
    if (n < 0) { /* the table cannot say: trace it */
        sr_ray_setup su;
        sr_ray_setup_from_scene(s, cam, &su);
        memcpy(su.direction, im->static_direction, sizeof su.direction);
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

sr_status stars_prepare(const sr_scene *s, const sr_sky *sky, const sr_camera *cam, const sr_table *t, int threads,
                        star_field *field, sr_error *err)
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
#pragma omp parallel for schedule(dynamic, 256) num_threads(threads)
    for (size_t i = 0; i < n_stars; i++) {
        double dir[3], T, brightness;
        sr_sky_star_at(sky, i, dir, &T, &brightness);
        sr_star_image im[SR_STAR_MAX_IMAGES];
        const int m = sr_star_images(s, cam, t, dir, im);
        for (int q = 0; q < m; q++) {
            const sr_star_image *p = &im[q];
            if (!p->in_front || !(p->x > x0 - STAR_REACH - 1 && p->x < x0 + cw + STAR_REACH + 1 &&
                                  p->y > y0 - STAR_REACH - 1 && p->y < y0 + ch + STAR_REACH + 1))
                continue;
            if (behind_the_disk(s, cam, t, e1, p))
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
            sr_colour_blackbody(colours, p->shift * T,
                                gain * brightness * p->magnification / sr_colour_luminance(colours, T), rgb);
            for (int k = 0; k < 3; k++)
                sp->rgb[k] = (float)rgb[k];
        }
    }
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

void stars_row_light(const star_field *field, int j, float *light, int *lo, int *hi)
{
    const int cw = field->cw;
    *lo = cw, *hi = -1;
    for (int r = j - STAR_REACH; r <= j + STAR_REACH; r++) {
        /* the splats centred on window row r (those above or below the window sort before row 0 and after ch) */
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
    for (int i = lo; i <= hi; i++) /* screened over what the row shows */
        for (int ch = 0; ch < 3; ch++) {
            const double under = row[3 * i + ch] / 255.0, t = sr_tone(colours, light[3 * i + ch]);
            const double v = 1.0 - (1.0 - under) * (1.0 - t);
            row[3 * i + ch] = (uint8_t)(v >= 1 ? 255 : v <= 0 ? 0 : v * 255.0 + 0.5);
            light[3 * i + ch] = 0;
        }
}

void stars_free(star_field *field)
{
    free(field->splat);
    free(field->row_start);
    free(field->scratch);
    memset(field, 0, sizeof *field);
}
