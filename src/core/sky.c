/* sky.c — the celestial spheres a ray can land on.
 *
 * Owns: the opaque sr_sky (four-color, grid, the embedded star field, a star
 * catalogue, an equirectangular image, the uniform sky's placeholder) and its
 * read-only samplers: the sky as a map (sr_sky_sample), a star sky's diffuse
 * part alone, and its stars as a list (direction, blackbody temperature,
 * brightness) that the render draws as points (stars.c). Must
 * not: read files, print, keep mutable globals, or allocate in sr_sky_sample
 * (every render thread samples one shared sky).
 *
 * The four-colour and grid skies' lines are drawn for the footprint of the
 * sample that reads them (sr_sky_footprint): one pixel wide at any zoom,
 * the ink each sample's box holds (the rule: "four-color and grid" below).
 *
 * Directions are unit vectors in the hole's axes: theta = acos(z) in [0, pi]
 * (computed as atan2(rho, z), the same angle, accurate near the poles),
 * phi = atan2(y, x) wrapped to [0, 2 pi). Colours are display RGB in [0, 1].
 *
 * Stars are discs of fixed angular radius STAR_RADIUS (0.18 deg) with the
 * smooth profile (1 - t^2)^2, t = angle / radius, scaled by a peak that grows
 * with brightness (a peak above 1 saturates the core, so bright stars look
 * bigger). A star sample touches no trigonometry: it finds its cell in a
 * cube map (the face of the largest component, a gnomonic projection onto
 * it), whose cells list every star whose disc touches them; so one cell is
 * read, and the phi seam and the poles are not special. The Milky Way glow is
 * a cube-map texture read bilinearly.
 *
 * The embedded field is built from a fixed-seed splitmix64 stream with IEEE
 * basic operations only (+ - * / sqrt floor ldexp frexp: exp2_basic,
 * log2_basic, sincos_basic below), so its star table and glow texture do not
 * depend on the C library's libm (they can still differ in the last bit where
 * a compiler contracts a*b+c into a fused multiply-add, e.g. on aarch64).
 * Its Milky Way lies along the real galactic plane (IAU J2000 pole), where
 * the catalogue sky's would be. Build it once and share it: ~50 ms of CPU, 6 MB.
 */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#ifdef __SSE2__
#include <emmintrin.h>
#endif

#include "pairs.h"
#include "symray.h"

#define PI      3.14159265358979323846
#define TWO_PI  6.28318530717958647692
#define DEG     (PI / 180.0)
#define LN2     0.69314718055994530942
#define LOG10_2 0.30102999566398119521
#define LOG2_10 3.32192809488736234787

/* ----------------------------------------------------------- the sky object */

typedef enum { SKY_FOUR_COLOR, SKY_GRID, SKY_STARS, SKY_CATALOGUE, SKY_IMAGE, SKY_UNIFORM } sky_type;

typedef struct {
    double x, y, z;  /* unit direction */
    float peak;      /* profile peak, display units; > 1 saturates */
    float rgb[3];    /* tint, max component 1 */
    float temperature; /* K: the blackbody a point star is (render.c, stars.c) */
} sky_star;

/* Star index: a cube map of INDEX_N x INDEX_N cells per face (0.9 degree at
 * a face's centre, ~0.4 degree at its corners). */
enum { INDEX_N = 128, INDEX_CELLS = 6 * INDEX_N * INDEX_N };

typedef struct {
    sky_star *stars;
    size_t n;
    uint32_t *cell_start; /* INDEX_CELLS + 1 offsets into cell_star */
    uint32_t *cell_star;  /* star indices, grouped by cell */
} star_index;

typedef struct {
    float *rgb; /* w * h * 3, top row (theta = 0) first */
    int w, h;
} sky_image;

/* The Milky Way glow: a cube map of GLOW_N x GLOW_N RGB texels per face
 * (0.45 degree at a face's centre), plus a one-texel border. */
enum { GLOW_N = 256 };

struct sr_sky {
    sky_type type;
    uint64_t serial;  /* sr_sky_serial */
    sky_image image;  /* SKY_IMAGE */
    float *glow;      /* SKY_STARS */
    star_index index; /* SKY_STARS, SKY_CATALOGUE */
};

/* ------------------------------------------------------------- small tools */

static double clamp01(double v) { return v < 0.0 ? 0.0 : (v > 1.0 ? 1.0 : v); }

/* 2^x with basic IEEE operations only: x = k + j/8 + r, k integer, j in
 * 0..7, r in [0, 1/8); 2^x = 2^k (ldexp, exact) * 2^(j/8) (table) * e^(r ln 2)
 * (Taylor to degree 7, Horner: relative error < 1e-13). */
static double exp2_basic(double x) {
    static const double two_j8[8] = {
        1.0, 1.0905077326652577, 1.189207115002721, 1.2968395546510096,
        1.4142135623730951, 1.5422108254079407, 1.681792830507429, 1.8340080864093424,
    };
    if (x < -1000.0) return 0.0;
    if (x > 1000.0) return HUGE_VAL;
    double k = floor(x), f = x - k;
    int j = (int)(f * 8.0);
    if (j > 7) j = 7;
    double g = (f - j * 0.125) * LN2;
    double p = 1.0 / 5040;
    p = p * g + 1.0 / 720;
    p = p * g + 1.0 / 120;
    p = p * g + 1.0 / 24;
    p = p * g + 1.0 / 6;
    p = p * g + 0.5;
    p = p * g + 1.0;
    p = p * g + 1.0;
    return ldexp(p * two_j8[j], (int)k);
}

/* log2(x), x > 0, with basic operations only: x = m 2^e with m in
 * [sqrt(1/2), sqrt 2), ln m = 2 atanh(s), s = (m - 1) / (m + 1), |s| < 0.172. */
static double log2_basic(double x) {
    int e;
    double m = frexp(x, &e);
    if (m < 0.70710678118654752440) {
        m *= 2.0;
        e--;
    }
    double s = (m - 1.0) / (m + 1.0), s2 = s * s, p = s, sum = 0.0;
    for (int k = 1; k <= 23; k += 2) {
        sum += p / k;
        p *= s2;
    }
    return e + 2.0 * sum / LN2;
}

/* sin and cos of x with basic operations only: x reduced to [-pi, pi]
 * (fmod is exact), then Taylor series to x^27 (error < 1e-14). */
static void sincos_basic(double x, double *s, double *c) {
    x = fmod(x, TWO_PI);
    if (x > PI) x -= TWO_PI;
    if (x < -PI) x += TWO_PI;
    double x2 = x * x, ts = x, tc = 1.0, ss = x, cc = 1.0;
    for (int n = 1; n <= 13; n++) {
        ts *= -x2 / ((2.0 * n) * (2.0 * n + 1.0));
        tc *= -x2 / ((2.0 * n - 1.0) * (2.0 * n));
        ss += ts;
        cc += tc;
    }
    *s = ss;
    *c = cc;
}

/* The star (and glow) profile: (1 - t^2)^2 for t < 1, else 0; smooth (C1) at
 * both ends, half maximum at t = 0.541. */
static double bump(double t2) {
    if (t2 >= 1.0) return 0.0;
    double a = 1.0 - t2;
    return a * a;
}

/* theta in [0, pi], phi in [0, 2 pi) and sin(theta) of a direction. */
static void dir_angles(const double d[3], double *theta, double *phi, double *sin_theta) {
    double rho = sqrt(d[0] * d[0] + d[1] * d[1]);
    double len = sqrt(rho * rho + d[2] * d[2]);
    *theta = atan2(rho, d[2]);
    *sin_theta = len > 0.0 ? rho / len : 0.0;
    double p = atan2(d[1], d[0]);
    if (p < 0.0) p += TWO_PI;
    if (p >= TWO_PI) p -= TWO_PI; /* -tiny + 2 pi rounds to 2 pi */
    *phi = p;
}

/* ------------------------------------------------------------- image sampler */

/* Bilinear, texel (i, j) centred at u = (i + 1/2) / w, v = (j + 1/2) / h;
 * u = 1 - phi / 2 pi wraps, v = theta / pi clamps. */
static void image_sample(const sky_image *im, double theta, double phi, float out[3]) {
    double x = (1.0 - phi / TWO_PI) * im->w - 0.5; /* in [-0.5, w - 0.5] */
    double y = theta / PI * im->h - 0.5;
    double fx = floor(x);
    double tx = x - fx;
    int i0 = (int)fx;
    if (i0 < 0) i0 += im->w;
    if (i0 >= im->w) i0 -= im->w;
    int i1 = i0 + 1 == im->w ? 0 : i0 + 1;
    int j0, j1;
    double ty;
    if (!(y > 0.0)) {
        j0 = j1 = 0;
        ty = 0.0;
    } else if (y >= im->h - 1) {
        j0 = j1 = im->h - 1;
        ty = 0.0;
    } else {
        double fy = floor(y);
        j0 = (int)fy;
        j1 = j0 + 1;
        ty = y - fy;
    }
    const float *a = im->rgb + ((size_t)j0 * im->w + i0) * 3;
    const float *b = im->rgb + ((size_t)j0 * im->w + i1) * 3;
    const float *c = im->rgb + ((size_t)j1 * im->w + i0) * 3;
    const float *e = im->rgb + ((size_t)j1 * im->w + i1) * 3;
    for (int k = 0; k < 3; k++) {
        double top = a[k] + (b[k] - a[k]) * tx;
        double bot = c[k] + (e[k] - c[k]) * tx;
        out[k] = (float)(top + (bot - top) * ty);
    }
}

/* ---------------------------------------------------------------- cube map */

/* Cube-map coordinates of d: face 0..5 is +x, -x, +y, -y, +z, -z (the axis
 * of d's largest component); (a, b) in [-1, 1] are the other two components,
 * in axis order, over the largest (the gnomonic projection onto the face). */
static int cube_of(const double d[3], double *a, double *b) {
    double ax = fabs(d[0]), ay = fabs(d[1]), az = fabs(d[2]);
    if (ax >= ay && ax >= az) {
        divide2(d[1], ax, d[2], ax, a, b); /* paired: a glow read per pixel waits on them */
        return d[0] > 0.0 ? 0 : 1;
    }
    if (ay >= az) {
        divide2(d[0], ay, d[2], ay, a, b);
        return d[1] > 0.0 ? 2 : 3;
    }
    divide2(d[0], az, d[1], az, a, b);
    return d[2] > 0.0 ? 4 : 5;
}

/* The unit direction at (a, b) on a face. */
static void cube_dir(int face, double a, double b, double d[3]) {
    int k = face / 2;
    double v[3];
    v[k] = face & 1 ? -1.0 : 1.0;
    v[k == 0 ? 1 : 0] = a;
    v[k == 2 ? 1 : 2] = b;
    double n = sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2]);
    d[0] = v[0] / n;
    d[1] = v[1] / n;
    d[2] = v[2] / n;
}

/* Cell (or texel) of a face coordinate in [-1, 1] on an n-cell edge. */
static int cube_cell(double a, int n) {
    int c = (int)((a + 1.0) * 0.5 * n);
    return c < 0 ? 0 : (c >= n ? n - 1 : c);
}

/* Where (a, b) on a face falls: the corner texel p00 of its four (the
 * others at p00 + 3, + 3 (n + 2), + 3 (n + 3)), returned, and the blend's
 * weights tx, ty. face, a, b: cube_of's. */
static const float *cube_texel(const float *rgb, int n, int face, double a, double b, double *tx, double *ty) {
    const int m = n + 2;
    double x = (a + 1.0) * 0.5 * n + 0.5, y = (b + 1.0) * 0.5 * n + 0.5; /* in [0.5, n + 0.5] */
    x = x < 0.0 ? 0.0 : (x > n ? n : x);
    y = y < 0.0 ? 0.0 : (y > n ? n : y);
    const int i0 = (int)x, j0 = (int)y;
    *tx = x - i0;
    *ty = y - j0;
    return rgb + (size_t)face * m * m * 3 + ((size_t)j0 * m + i0) * 3;
}

/* The bilinear blend of the four texels from p00 (cube_texel's), in floats'
 * differences and doubles' blends, clamped to [0, 1] if clamp is set. With
 * SSE2 the three channels go side by side, each lane the scalar steps' IEEE
 * result; it reads a fourth float past each texel pair (the next texel's
 * red, dropped: the map carries one float of padding at its end). */
static inline __attribute__((always_inline)) void cube_blend(const float *p00, int n, double tx, double ty, int clamp,
                                                           float out[3]) {
    const float *p01 = p00 + 3, *p10 = p00 + (size_t)(n + 2) * 3, *p11 = p10 + 3;
#ifdef __SSE2__
    const __m128 a00 = _mm_loadu_ps(p00), a10 = _mm_loadu_ps(p10);
    const __m128 dx0 = _mm_sub_ps(_mm_loadu_ps(p01), a00), dx1 = _mm_sub_ps(_mm_loadu_ps(p11), a10);
    const __m128d vx = _mm_set1_pd(tx), vy = _mm_set1_pd(ty);
    const __m128d top_rg = _mm_add_pd(_mm_cvtps_pd(a00), _mm_mul_pd(_mm_cvtps_pd(dx0), vx));
    const __m128d bot_rg = _mm_add_pd(_mm_cvtps_pd(a10), _mm_mul_pd(_mm_cvtps_pd(dx1), vx));
    const __m128d top_b =
        _mm_add_pd(_mm_cvtps_pd(_mm_movehl_ps(a00, a00)), _mm_mul_pd(_mm_cvtps_pd(_mm_movehl_ps(dx0, dx0)), vx));
    const __m128d bot_b =
        _mm_add_pd(_mm_cvtps_pd(_mm_movehl_ps(a10, a10)), _mm_mul_pd(_mm_cvtps_pd(_mm_movehl_ps(dx1, dx1)), vx));
    const __m128 rg = _mm_cvtpd_ps(_mm_add_pd(top_rg, _mm_mul_pd(_mm_sub_pd(bot_rg, top_rg), vy)));
    const __m128 b = _mm_cvtpd_ps(_mm_add_pd(top_b, _mm_mul_pd(_mm_sub_pd(bot_b, top_b), vy)));
    __m128 v = _mm_movelh_ps(rg, b);
    if (clamp) /* clamp01: max(0, v), min(1, v) return v itself for a NaN, as its compares do */
        v = _mm_min_ps(_mm_set1_ps(1.0f), _mm_max_ps(_mm_setzero_ps(), v));
    float lanes[4];
    _mm_storeu_ps(lanes, v);
    out[0] = lanes[0], out[1] = lanes[1], out[2] = lanes[2];
#else
    for (int k = 0; k < 3; k++) {
        double top = p00[k] + (p01[k] - p00[k]) * tx;
        double bot = p10[k] + (p11[k] - p10[k]) * tx;
        out[k] = (float)(top + (bot - top) * ty);
        if (clamp)
            out[k] = (float)clamp01(out[k]);
    }
#endif
}

/* Bilinear read of an RGB cube map of n x n texels per face plus a border
 * texel on each side ((n + 2)^2 per face) and one float of padding;
 * texel (i, j) is centred at a = 2 (i - 1/2) / n - 1, so the border lies
 * just beyond the face edge and two faces agree along their shared edge. */
static void cube_sample(const float *rgb, int n, int face, double a, double b, float out[3]) {
    double tx, ty;
    const float *p00 = cube_texel(rgb, n, face, a, b, &tx, &ty);
    cube_blend(p00, n, tx, ty, 0, out);
}

/* ------------------------------------------------------------- star index */

#define STAR_RADIUS (0.18 * DEG)
/* 1 - cos(STAR_RADIUS) ~ STAR_RADIUS^2 / 2: the profile's t^2 is (1 - cos a) / this. */
#define STAR_ONE_MINUS_COS (STAR_RADIUS * STAR_RADIUS / 2.0)

/* Profile peak of a star of visual magnitude m: 1.2 * 10^(-0.4 gamma (m - 1)),
 * gamma = 0.45 (a display compression of the 2.5-magnitude flux scale):
 * m = 6.5 peaks at 0.12, m = 1 at 1.2, Sirius (-1.46) at 3.4. */
static float star_peak(double m) {
    if (!(m > -30.0)) m = -30.0;
    if (m > 30.0) m = 30.0;
    return (float)(1.2 * exp2_basic(-0.4 * 0.45 * (m - 1.0) * LOG2_10));
}

static uint32_t index_cell_of(int face, double a, double b) {
    return ((uint32_t)face * INDEX_N + (uint32_t)cube_cell(b, INDEX_N)) * INDEX_N +
           (uint32_t)cube_cell(a, INDEX_N);
}

enum { RING = 24 };

/* Calls fn(ctx, cell) for every cell the disc of star s may touch. The disc
 * lies inside the geodesic 24-gon with vertices at 1.02 STAR_RADIUS (its
 * inradius is 1.011 of that); a gnomonic projection maps geodesics to lines,
 * so on each face the 24-gon's projected bounding box holds the disc's. A
 * face some vertex is not in front of (component <= 0.05) is > 87 degrees
 * from the star: the disc cannot reach it. */
static void index_cover(const sky_star *s, double ring[RING][2],
                        void (*fn)(void *ctx, uint32_t cell), void *ctx) {
    const double R = 1.02 * STAR_RADIUS;
    double c = 1.0 - R * R / 2.0, sn = R; /* cos R, sin R to 1e-11: plenty here */
    double p[3] = {s->x, s->y, s->z};
    /* Tangent basis: e1 = p x (the axis least along p), e2 = p x e1. */
    double ax[3] = {0.0, 0.0, 0.0};
    int k = fabs(p[0]) <= fabs(p[1]) && fabs(p[0]) <= fabs(p[2]) ? 0 : (fabs(p[1]) <= fabs(p[2]) ? 1 : 2);
    ax[k] = 1.0;
    double e1[3] = {p[1] * ax[2] - p[2] * ax[1], p[2] * ax[0] - p[0] * ax[2], p[0] * ax[1] - p[1] * ax[0]};
    double n1 = sqrt(e1[0] * e1[0] + e1[1] * e1[1] + e1[2] * e1[2]);
    for (int i = 0; i < 3; i++) e1[i] /= n1;
    double e2[3] = {p[1] * e1[2] - p[2] * e1[1], p[2] * e1[0] - p[0] * e1[2], p[0] * e1[1] - p[1] * e1[0]};
    double v[RING][3];
    for (int r = 0; r < RING; r++)
        for (int i = 0; i < 3; i++) v[r][i] = c * p[i] + sn * (ring[r][0] * e1[i] + ring[r][1] * e2[i]);
    for (int face = 0; face < 6; face++) {
        int axis = face / 2, i1 = axis == 0 ? 1 : 0, i2 = axis == 2 ? 1 : 2;
        double sg = face & 1 ? -1.0 : 1.0;
        /* A face's points have that component >= 1/sqrt(3) = 0.577. */
        if (sg * p[axis] < 0.5) continue;
        double amin = HUGE_VAL, amax = -HUGE_VAL, bmin = HUGE_VAL, bmax = -HUGE_VAL;
        int front = 1;
        for (int r = 0; r < RING && front; r++) {
            double w = sg * v[r][axis];
            if (w <= 0.05) {
                front = 0;
                break;
            }
            double a = v[r][i1] / w, b = v[r][i2] / w;
            amin = a < amin ? a : amin;
            amax = a > amax ? a : amax;
            bmin = b < bmin ? b : bmin;
            bmax = b > bmax ? b : bmax;
        }
        if (!front || amax < -1.0 || amin > 1.0 || bmax < -1.0 || bmin > 1.0) continue;
        int c0 = cube_cell(amin, INDEX_N), c1 = cube_cell(amax, INDEX_N);
        int r0 = cube_cell(bmin, INDEX_N), r1 = cube_cell(bmax, INDEX_N);
        for (int row = r0; row <= r1; row++)
            for (int col = c0; col <= c1; col++)
                fn(ctx, ((uint32_t)face * INDEX_N + (uint32_t)row) * INDEX_N + (uint32_t)col);
    }
}

static void cover_count(void *ctx, uint32_t cell) { ((uint32_t *)ctx)[cell + 1]++; }

typedef struct {
    uint32_t *fill; /* next free slot per cell */
    uint32_t *cell_star;
    uint32_t star;
} cover_fill_ctx;

static void cover_fill(void *ctx, uint32_t cell) {
    cover_fill_ctx *f = ctx;
    f->cell_star[f->fill[cell]++] = f->star;
}

/* Builds the cell index over ix->stars (already filled). 0, or -1 when out
 * of memory (what was allocated is left for index_free). */
static int index_build(star_index *ix) {
    const uint32_t cells = INDEX_CELLS;
    double ring[RING][2];
    for (int r = 0; r < RING; r++) {
        ring[r][0] = cos(TWO_PI * r / RING);
        ring[r][1] = sin(TWO_PI * r / RING);
    }
    ix->cell_start = calloc((size_t)cells + 1, sizeof *ix->cell_start);
    if (!ix->cell_start) return -1;
    for (size_t i = 0; i < ix->n; i++) index_cover(&ix->stars[i], ring, cover_count, ix->cell_start);
    for (uint32_t c = 0; c < cells; c++) ix->cell_start[c + 1] += ix->cell_start[c];
    uint32_t *fill = malloc((size_t)cells * sizeof *fill);
    ix->cell_star = malloc(((size_t)ix->cell_start[cells] + 1) * sizeof *ix->cell_star);
    if (!fill || !ix->cell_star) {
        free(fill);
        return -1;
    }
    memcpy(fill, ix->cell_start, (size_t)cells * sizeof *fill);
    cover_fill_ctx f = {fill, ix->cell_star, 0};
    for (size_t i = 0; i < ix->n; i++) {
        f.star = (uint32_t)i;
        index_cover(&ix->stars[i], ring, cover_fill, &f);
    }
    free(fill);
    return 0;
}

static void index_free(star_index *ix) {
    free(ix->stars);
    free(ix->cell_start);
    free(ix->cell_star);
}

/* Adds the light of every star whose disc holds d (on cube face face at
 * (a, b): cube_of's, which the glow reads too). */
static void index_sample(const star_index *ix, const double d[3], int face, double a, double b, double acc[3]) {
    uint32_t cell = index_cell_of(face, a, b);
    for (uint32_t k = ix->cell_start[cell]; k < ix->cell_start[cell + 1]; k++) {
        const sky_star *s = &ix->stars[ix->cell_star[k]];
        double one_minus_cos = 1.0 - (s->x * d[0] + s->y * d[1] + s->z * d[2]);
        double f = bump(one_minus_cos / STAR_ONE_MINUS_COS);
        if (f > 0.0) {
            double w = f * s->peak;
            acc[0] += w * s->rgb[0];
            acc[1] += w * s->rgb[1];
            acc[2] += w * s->rgb[2];
        }
    }
}

/* --------------------------------------------------- the embedded star field */

/* splitmix64 (Steele, Lea & Flood 2014): the fixed-seed stream. */
static uint64_t splitmix64(uint64_t *state) {
    uint64_t z = (*state += 0x9e3779b97f4a7c15u);
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9u;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebu;
    return z ^ (z >> 31);
}

/* Uniform in (0, 1], exact (53 random bits). */
static double unit_open0(uint64_t *st) { return (double)((splitmix64(st) >> 11) + 1) * 0x1p-53; }

/* Uniform on the sphere: a point uniform in the unit ball, normalised
 * (rejection keeps it to basic operations). */
static void random_direction(uint64_t *st, double d[3]) {
    for (;;) {
        double x = 2.0 * unit_open0(st) - 1.0;
        double y = 2.0 * unit_open0(st) - 1.0;
        double z = 2.0 * unit_open0(st) - 1.0;
        double r2 = x * x + y * y + z * z;
        if (r2 > 1e-6 && r2 <= 1.0) {
            double r = sqrt(r2);
            d[0] = x / r;
            d[1] = y / r;
            d[2] = z / r;
            return;
        }
    }
}

/* Equatorial (J2000) to galactic axes, IAU 1958 / Hipparcos vol. 1 §1.5.3:
 * rows are the galactic x (toward the centre), y, and north pole. */
static const double GAL[3][3] = {
    {-0.0548755604, -0.8734370902, -0.4838350155},
    {+0.4941094279, -0.4448296300, +0.7469822445},
    {-0.8676661490, -0.1980763734, +0.4559837762},
};

/* sin of the galactic latitude of d. */
static double galactic_sinb(const double d[3]) {
    return GAL[2][0] * d[0] + GAL[2][1] * d[1] + GAL[2][2] * d[2];
}

/* Star tints by spectral class (B, A, F, G, K, M), pale so stars stay
 * star-like; weights roughly those of naked-eye stars. */
static const float TINT[6][3] = {
    {0.74f, 0.84f, 1.00f}, {0.90f, 0.94f, 1.00f}, {1.00f, 1.00f, 0.96f},
    {1.00f, 0.94f, 0.82f}, {1.00f, 0.84f, 0.66f}, {1.00f, 0.74f, 0.56f},
};
static const unsigned TINT_CUM[6] = {12, 32, 50, 68, 92, 100}; /* percent */
/* The classes' blackbody temperatures (K), typical of their main-sequence
 * stars: what a point star's light is. */
static const float CLASS_T[6] = {15000.0f, 9500.0f, 6900.0f, 5700.0f, 4400.0f, 3300.0f};

/* Star populations of the embedded field: a field population to 7.0 mag with
 * counts N(<m) ~ 10^(0.5 m), as in the real sky (~14 stars brighter than
 * 1st magnitude, ~4400 brighter than 6th), mildly crowded toward the
 * galactic plane; and fainter stars concentrated in it, the Milky Way's
 * grain. 20000 in all. */
typedef struct {
    int count;
    double m_max, m_min;
    double crowding; /* 0: uniform; 1: only near the plane */
    double width;    /* sin b scale of the crowding */
} star_population;

static const star_population POPULATIONS[] = {
    {14000, 7.0, -1.5, 0.35, 0.25},
    {6000, 8.2, 6.6, 0.92, 0.12},
};

#define STARS_SEED 0x73796d7261792121u /* "symray!!" */

static int stars_generate(star_index *ix) {
    size_t n = 0;
    for (size_t p = 0; p < sizeof POPULATIONS / sizeof *POPULATIONS; p++) n += POPULATIONS[p].count;
    ix->stars = malloc(n * sizeof *ix->stars);
    if (!ix->stars) return -1;
    uint64_t st = STARS_SEED;
    size_t k = 0;
    for (size_t p = 0; p < sizeof POPULATIONS / sizeof *POPULATIONS; p++) {
        const star_population *pop = &POPULATIONS[p];
        for (int i = 0; i < pop->count;) {
            double d[3];
            random_direction(&st, d);
            /* m = m_max + 2 log10 u gives N(<m) ~ 10^(0.5 m). */
            double m = pop->m_max + 2.0 * LOG10_2 * log2_basic(unit_open0(&st));
            double keep = unit_open0(&st);
            unsigned cls = (unsigned)(splitmix64(&st) % 100u);
            if (m < pop->m_min) continue;
            double q = galactic_sinb(d) / pop->width;
            double near = 1.0 / ((1.0 + q * q) * (1.0 + q * q));
            if (keep > 1.0 - pop->crowding + pop->crowding * near) continue;
            sky_star *s = &ix->stars[k++];
            s->x = d[0];
            s->y = d[1];
            s->z = d[2];
            s->peak = star_peak(m);
            int t = 0;
            while (cls >= TINT_CUM[t]) t++;
            memcpy(s->rgb, TINT[t], sizeof s->rgb);
            s->temperature = CLASS_T[t];
            i++;
        }
    }
    ix->n = k;
    return 0;
}

/* Smooth value noise on a 3-D integer lattice (trilinear, smoothstep
 * weights), in [0, 1]; fbm sums octaves of doubling frequency. */
static uint32_t hash3(int32_t x, int32_t y, int32_t z, uint32_t seed) {
    uint32_t h = seed ^ ((uint32_t)x * 0x8da6b343u) ^ ((uint32_t)y * 0xd8163841u) ^
                 ((uint32_t)z * 0xcb1ab31fu);
    h ^= h >> 16;
    h *= 0x7feb352du;
    h ^= h >> 15;
    h *= 0x846ca68bu;
    h ^= h >> 16;
    return h;
}

static double value_noise(double x, double y, double z, uint32_t seed) {
    double fx = floor(x), fy = floor(y), fz = floor(z);
    int32_t ix = (int32_t)fx, iy = (int32_t)fy, iz = (int32_t)fz;
    double tx = x - fx, ty = y - fy, tz = z - fz;
    tx = tx * tx * (3.0 - 2.0 * tx);
    ty = ty * ty * (3.0 - 2.0 * ty);
    tz = tz * tz * (3.0 - 2.0 * tz);
    double c[2][2][2];
    for (int a = 0; a < 2; a++)
        for (int b = 0; b < 2; b++)
            for (int e = 0; e < 2; e++)
                c[a][b][e] = hash3(ix + a, iy + b, iz + e, seed) * 0x1p-32;
    double x00 = c[0][0][0] + (c[1][0][0] - c[0][0][0]) * tx;
    double x10 = c[0][1][0] + (c[1][1][0] - c[0][1][0]) * tx;
    double x01 = c[0][0][1] + (c[1][0][1] - c[0][0][1]) * tx;
    double x11 = c[0][1][1] + (c[1][1][1] - c[0][1][1]) * tx;
    double y0 = x00 + (x10 - x00) * ty, y1 = x01 + (x11 - x01) * ty;
    return y0 + (y1 - y0) * tz;
}

static double fbm(const double d[3], double freq, int octaves, uint32_t seed) {
    double sum = 0.0, amp = 0.5, norm = 0.0;
    for (int o = 0; o < octaves; o++) {
        sum += amp * value_noise(d[0] * freq, d[1] * freq, d[2] * freq, seed + 977u * o);
        norm += amp;
        amp *= 0.5;
        freq *= 2.03;
    }
    return sum / norm;
}

static double smoothstep(double e0, double e1, double x) {
    double t = clamp01((x - e0) / (e1 - e0));
    return t * t * (3.0 - 2.0 * t);
}

/* e^(-x), basic operations only; 0 below e^-40. */
static double exp_neg(double x) { return x > 40.0 ? 0.0 : exp2_basic(-x / LN2); }

/* The Milky Way glow along the galactic plane at d (display RGB): a band
 * whose width and brightness grow toward the galactic centre and bulge,
 * broken into clouds by low-frequency noise and cut by a dusty rift. */
static void milky_way(const double d[3], float out[3]) {
    double gx = GAL[0][0] * d[0] + GAL[0][1] * d[1] + GAL[0][2] * d[2];
    double sb = galactic_sinb(d);
    out[0] = out[1] = out[2] = 0.0f;
    if (fabs(sb) > 0.75) return;
    double toward = 0.5 * (1.0 + gx);                 /* 1 at the centre, 0 at the anticentre */
    double bulge = exp_neg((1.0 - gx) / 0.018);       /* ~11 degree core round the centre */
    double width = 0.075 + 0.07 * toward * toward;    /* sin b scale of the disc */
    double q = sb / width;
    double band = 0.55 * bulge;
    if (q * q < 9.0) { /* beyond 3 widths the disc is < 1e-4: skip it */
        double disc = exp_neg(q * q) * (0.45 + 0.55 * toward * toward);
        double star_clouds = 0.55 + 0.9 * fbm(d, 1.6, 2, 0x2bu); /* Scutum, Cygnus, ... */
        double clumps = smoothstep(0.28, 0.72, fbm(d, 4.0, 5, 0x51u));
        band += disc * star_clouds * (0.25 + 1.35 * clumps);
    }
    /* The rift: dark lanes just off the mid-plane, strongest toward the centre. */
    double rq = (sb - 0.012) / (0.035 + 0.02 * toward);
    if (rq * rq < 9.0) {
        double lane = exp_neg(rq * rq) * smoothstep(0.44, 0.64, fbm(d, 7.0, 4, 0xd5u));
        band *= 1.0 - (0.45 + 0.45 * toward) * lane;
    }
    double halo = 0.010 * bump((sb / 0.75) * (sb / 0.75)); /* faint wide glow */
    double v = 0.21 * band + halo;
    /* Warm toward the bulge, blue-white along the outer disc. */
    double warm = clamp01(1.3 * toward * toward * toward + 0.8 * bulge);
    out[0] = (float)(v * (0.78 + 0.22 * warm));
    out[1] = (float)(v * (0.84 + 0.02 * warm));
    out[2] = (float)(v * (1.00 - 0.27 * warm));
}

/* Renders the glow into its cube map, texel by texel, borders included
 * (cube_dir is valid a little beyond a face). */
static float *glow_build(void) {
    const int m = GLOW_N + 2;
    /* one float more: cube_blend reads texels four floats at a time */
    float *rgb = calloc((size_t)6 * m * m * 3 + 1, sizeof *rgb);
    if (!rgb) return NULL;
    float *t = rgb;
    for (int face = 0; face < 6; face++)
        for (int j = 0; j < m; j++)
            for (int i = 0; i < m; i++, t += 3) {
                double d[3];
                cube_dir(face, 2.0 * (i - 0.5) / GLOW_N - 1.0, 2.0 * (j - 0.5) / GLOW_N - 1.0, d);
                milky_way(d, t);
            }
    return rgb;
}

/* ------------------------------------------------------ four-color and grid */

/* Their lines are ideal circles of a latitude-longitude net drawn one pixel
 * wide (sr_sky_footprint in symray.h has the rule): a line's half-width on
 * the sky is half its pixel's span across it, at most LINE_MAX_FRACTION of
 * the spacing, and a sample is the ink its own box holds. A fixed width on
 * the sky broke a line into dots where lensing squeezes the sky (0.3 deg
 * point-sampled at a few degrees a pixel near the shadow) and, zoomed in,
 * filled whole frames: a deep rung's view spans less latitude than the
 * equator's 0.3 deg, so its bands were all line (0.7 of their colour). */
#define LINE_MAX_FRACTION 0.05

/* The ink of one band [-h, h] over the box [d - w/2, d + w/2], as a fraction. */
static double single_cover(double d, double h, double w)
{
    double lo = d - 0.5 * w, hi = d + 0.5 * w;
    lo = lo > -h ? lo : -h;
    hi = hi < h ? hi : h;
    return hi > lo ? (hi - lo) / w : 0.0;
}

/* The ink of the bands [k sp - h, k sp + h] (k integer) in [-h, y]. */
static double ink_below(double y, double sp, double h)
{
    double u = y + h, k = floor(u / sp), r = u - k * sp;
    return 2.0 * h * k + (r < 2.0 * h ? r : 2.0 * h);
}

/* The ink of the bands [k sp - h, k sp + h] over the box [x - w/2, x + w/2]:
 * from the nearest band where box and band fit in one spacing (precise for
 * the tiny boxes of a deep zoom), else from the bands' running total. */
static double band_cover(double x, double sp, double h, double w)
{
    if (!(2.0 * h < sp)) /* bands that touch (meridians at a pole): all ink */
        return 1.0;
    if (w + 2.0 * h < sp)
        return single_cover(fabs(x - sp * floor(x / sp + 0.5)), h, w);
    double c = (ink_below(x + 0.5 * w, sp, h) - ink_below(x - 0.5 * w, sp, h)) / w;
    return c < 1.0 ? c : 1.0;
}

/* A footprint's span made safe to divide by: NaN or none is the point
 * footprint's, and beyond a turn the net is its mean anyway. */
static inline double span_of(double span)
{
    if (!(span > 1e-300))
        return span == 0.0 ? 1e-300 : SR_SKY_POINT_FOOTPRINT;
    return span < 4.0 * PI ? span : 4.0 * PI;
}

/* A sample's place in a net of spacing sp and what its lines give it, in
 * arcs of sky (rad): across the parallels (theta) and across the meridians
 * (phi; phi's own units are the arc over sin theta). Most samples lie
 * farther from both than a line's half-width and half their box: no ink,
 * found without a divide. */
typedef struct {
    double h_theta, w_theta, h_phi, w_phi; /* half-widths and boxes, arcs */
    double d_theta, d_phi;                 /* arcs to the nearest parallel and meridian */
} net_place;

/* The arc from x to the nearest multiple of sp. */
static double to_nearest(double x, double sp, double inv_sp) { return fabs(x - sp * floor(x * inv_sp + 0.5)); }

static inline net_place net_of(const sr_sky_footprint *fp, double sp, double theta, double phi, double sin_theta)
{
    const sr_sky_footprint point = {SR_SKY_POINT_FOOTPRINT, SR_SKY_POINT_FOOTPRINT, 1};
    if (!fp)
        fp = &point;
    const double st = span_of(fp->theta), sf = span_of(fp->phi), inv_n = fp->n > 1 ? 1.0 / fp->n : 1.0;
    const double cap = LINE_MAX_FRACTION * sp, inv_sp = 1.0 / sp;
    return (net_place){.h_theta = 0.5 * st < cap ? 0.5 * st : cap, .w_theta = st * inv_n,
                       .h_phi = 0.5 * sf < cap ? 0.5 * sf : cap, .w_phi = sf * inv_n,
                       .d_theta = to_nearest(theta, sp, inv_sp), .d_phi = to_nearest(phi, sp, inv_sp) * sin_theta};
}

/* The ink of the net's parallels and of its meridians, joined. */
static inline double net_ink(const net_place *np, double theta, double phi, double sp, double sin_theta)
{
    double a = 0.0, b = 0.0;
    if (np->d_theta < np->h_theta + 0.5 * np->w_theta)
        a = band_cover(theta, sp, np->h_theta, np->w_theta);
    if (np->d_phi < np->h_phi + 0.5 * np->w_phi) /* at a pole too (d_phi 0): the meridians meet there */
        b = band_cover(phi, sp, np->h_phi / sin_theta, np->w_phi / sin_theta);
    return a + b - a * b;
}

/* One line's ink (the grid's equator and prime meridian), at arc d from it. */
static double line_ink(double d, double h, double w)
{
    return d < h + 0.5 * w ? single_cover(d, h, w) : 0.0;
}

/* Fig. 7 of Satoh et al. (2001): one plain colour per phi quadrant. */
static const float QUADRANT[4][3] = {
    {0.86f, 0.16f, 0.13f}, /* [0, 90):    red */
    {0.16f, 0.70f, 0.22f}, /* [90, 180):  green */
    {0.17f, 0.32f, 0.90f}, /* [180, 270): blue */
    {0.96f, 0.84f, 0.16f}, /* [270, 360): yellow */
};

#define FOUR_COLOR_NET (30.0 * DEG)
#define FOUR_COLOR_INK 0.30 /* a line darkens its quadrant's colour by this */

/* The quadrants' colour averaged over the box [phi - w/2, phi + w/2] (a
 * box that crosses a quadrant's edge: near a meridian of the net), each
 * quadrant by its share. */
static void quadrant_average(double phi, double w, double out[3])
{
    const double q = PI / 2.0;
    if (!(w < TWO_PI)) {
        for (int k = 0; k < 3; k++)
            out[k] = 0.25 * (QUADRANT[0][k] + QUADRANT[1][k] + QUADRANT[2][k] + QUADRANT[3][k]);
        return;
    }
    const double a = phi - 0.5 * w, b = phi + 0.5 * w;
    out[0] = out[1] = out[2] = 0.0;
    for (double x = a, qi = floor(a / q); x < b; qi += 1.0) {
        double next = (qi + 1.0) * q < b ? (qi + 1.0) * q : b;
        int i = (((int)qi % 4) + 4) % 4;
        for (int k = 0; k < 3; k++)
            out[k] += (next - x) * QUADRANT[i][k];
        x = next;
    }
    for (int k = 0; k < 3; k++)
        out[k] /= w;
}

static void four_color_sample(double theta, double phi, double sin_theta, const sr_sky_footprint *fp, float out[3])
{
    const net_place np = net_of(fp, FOUR_COLOR_NET, theta, phi, sin_theta);
    double c[3];
    if (np.d_phi < 0.5 * np.w_phi) { /* the box reaches a meridian, which may be a quadrant's edge */
        quadrant_average(phi, np.w_phi / sin_theta, c);
    } else {
        int q = (int)(phi / (PI / 2.0));
        if (q > 3)
            q = 3;
        for (int k = 0; k < 3; k++)
            c[k] = QUADRANT[q][k];
    }
    double shade = 1.0 - FOUR_COLOR_INK * net_ink(&np, theta, phi, FOUR_COLOR_NET, sin_theta);
    for (int k = 0; k < 3; k++)
        out[k] = (float)(c[k] * shade);
}

#define GRID_NET (15.0 * DEG)

static const float GRID_BACK[3] = {0.020f, 0.024f, 0.045f};
static const float GRID_INK[3] = {0.80f, 0.82f, 0.86f};
static const float GRID_EQUATOR[3] = {0.20f, 0.80f, 1.00f};  /* theta = 90: cyan */
static const float GRID_MERIDIAN[3] = {1.00f, 0.36f, 0.20f}; /* phi = 0: orange-red */

static void mix3(double c[3], const float ink[3], double f) {
    for (int k = 0; k < 3; k++) c[k] += (ink[k] - c[k]) * f;
}

static void grid_sample(double theta, double phi, double sin_theta, const sr_sky_footprint *fp, float out[3])
{
    const net_place np = net_of(fp, GRID_NET, theta, phi, sin_theta);
    double c[3] = {GRID_BACK[0], GRID_BACK[1], GRID_BACK[2]};
    mix3(c, GRID_INK, net_ink(&np, theta, phi, GRID_NET, sin_theta));
    mix3(c, GRID_EQUATOR, line_ink(fabs(theta - PI / 2.0), np.h_theta, np.w_theta));
    mix3(c, GRID_MERIDIAN, line_ink((phi > PI ? TWO_PI - phi : phi) * sin_theta, np.h_phi, np.w_phi));
    for (int k = 0; k < 3; k++) out[k] = (float)c[k];
}

/* ------------------------------------------------------------ constructors */

static sr_sky *sky_alloc(sky_type t) {
    static _Atomic uint64_t made;
    sr_sky *s = calloc(1, sizeof *s);
    if (s) {
        s->type = t;
        s->serial = ++made;
    }
    return s;
}

sr_sky *sr_sky_new_four_color(void) { return sky_alloc(SKY_FOUR_COLOR); }

sr_sky *sr_sky_new_grid(void) { return sky_alloc(SKY_GRID); }

/* Paints nothing: the light of sky.kind uniform is the scene's (render.c). */
sr_sky *sr_sky_new_uniform(void) { return sky_alloc(SKY_UNIFORM); }

sr_sky *sr_sky_new_stars(void) {
    sr_sky *s = sky_alloc(SKY_STARS);
    if (!s) return NULL;
    if (stars_generate(&s->index) != 0 || index_build(&s->index) != 0 ||
        !(s->glow = glow_build())) {
        sr_sky_free(s);
        return NULL;
    }
    return s;
}

/* Stars with a non-finite direction or magnitude are left out; the rest are
 * white (a catalogue row carries no colour): as light, blackbodies at
 * SR_CATALOGUE_STAR_T. */
sr_sky *sr_sky_new_catalogue(const sr_star *stars, size_t n) {
    if (!stars && n > 0) return NULL;
    if (n > UINT32_MAX / 16) return NULL; /* the index counts <= 12 cells a star in uint32 */
    sr_sky *s = sky_alloc(SKY_CATALOGUE);
    if (!s) return NULL;
    s->index.stars = malloc((n ? n : 1) * sizeof *s->index.stars);
    if (!s->index.stars) {
        sr_sky_free(s);
        return NULL;
    }
    size_t k = 0;
    for (size_t i = 0; i < n; i++) {
        double t = stars[i].theta, p = stars[i].phi, m = stars[i].magnitude;
        if (!isfinite(t) || !isfinite(p) || !isfinite(m)) continue;
        sky_star *o = &s->index.stars[k++];
        double st, ct, sp, cp;
        sincos_basic(t, &st, &ct);
        sincos_basic(p, &sp, &cp);
        o->x = st * cp;
        o->y = st * sp;
        o->z = ct;
        o->peak = star_peak(m);
        o->rgb[0] = o->rgb[1] = o->rgb[2] = 1.0f;
        o->temperature = (float)SR_CATALOGUE_STAR_T;
    }
    s->index.n = k;
    if (index_build(&s->index) != 0) {
        sr_sky_free(s);
        return NULL;
    }
    return s;
}

sr_sky *sr_sky_new_image(const float *rgb, int w, int h) {
    if (!rgb || w <= 0 || h <= 0 || (size_t)w > SIZE_MAX / 3 / sizeof(float) / (size_t)h)
        return NULL;
    sr_sky *s = sky_alloc(SKY_IMAGE);
    if (!s) return NULL;
    size_t bytes = (size_t)w * (size_t)h * 3 * sizeof(float);
    s->image.rgb = malloc(bytes);
    if (!s->image.rgb) {
        sr_sky_free(s);
        return NULL;
    }
    memcpy(s->image.rgb, rgb, bytes);
    s->image.w = w;
    s->image.h = h;
    return s;
}

void sr_sky_free(sr_sky *sky) {
    if (!sky) return;
    index_free(&sky->index);
    free(sky->image.rgb);
    free(sky->glow);
    free(sky);
}

/* ----------------------------------------------------------------- sampler */

/* Whether the glow can be read along d: finite and not zero (one sum of
 * magnitudes tells: NaN, an infinity or all zeros fail it). */
static int glow_direction(const double d[3]) {
    const double size = fabs(d[0]) + fabs(d[1]) + fabs(d[2]);
    return size > 0.0 && size < INFINITY;
}

void sr_sky_sample_diffuse(const sr_sky *sky, const double dir[3], float rgb[3]) {
    rgb[0] = rgb[1] = rgb[2] = 0.0f;
    if (!sky || (sky->type != SKY_STARS && sky->type != SKY_CATALOGUE)) {
        sr_sky_sample(sky, dir, rgb);
        return;
    }
    if (!sky->glow || !glow_direction(dir))
        return;
    double a, b, tx, ty;
    const int face = cube_of(dir, &a, &b);
    const float *p00 = cube_texel(sky->glow, GLOW_N, face, a, b, &tx, &ty);
    cube_blend(p00, GLOW_N, tx, ty, 1, rgb);
}

/* A batch's glow reads are scattered over a 4.8 MB texture (lensing maps
 * neighbouring pixels far apart on the sky near the shadow), past the core's
 * L2: the texels' addresses are found and their lines prefetched for the
 * whole batch before any is read, so the misses overlap. The same texel and
 * blend as sr_sky_sample_diffuse (cube_texel, cube_blend), bit for bit. */
enum { GLOW_BATCH = 64 };

void sr_sky_sample_diffuse_batch(const sr_sky *sky, int n, const double (*dir)[3], const unsigned char *want,
                                 float (*rgb)[3]) {
    if (!sky || (sky->type != SKY_STARS && sky->type != SKY_CATALOGUE) || !sky->glow) {
        for (int k = 0; k < n; k++)
            if (want[k]) sr_sky_sample_diffuse(sky, dir[k], rgb[k]);
        return;
    }
    const int m = GLOW_N + 2;
    for (int k0 = 0; k0 < n; k0 += GLOW_BATCH) {
        const int len = n - k0 < GLOW_BATCH ? n - k0 : GLOW_BATCH;
        const float *texel[GLOW_BATCH];
        double tx[GLOW_BATCH], ty[GLOW_BATCH];
        for (int q = 0; q < len; q++) {
            const double *d = dir[k0 + q];
            texel[q] = NULL;
            if (!want[k0 + q] || !glow_direction(d))
                continue;
            double a, b;
            const int face = cube_of(d, &a, &b);
            texel[q] = cube_texel(sky->glow, GLOW_N, face, a, b, &tx[q], &ty[q]);
            __builtin_prefetch(texel[q]);
            __builtin_prefetch(texel[q] + 5); /* the pair may straddle a line */
            __builtin_prefetch(texel[q] + (size_t)m * 3);
            __builtin_prefetch(texel[q] + (size_t)m * 3 + 5);
        }
        for (int q = 0; q < len; q++) {
            float *out = rgb[k0 + q];
            if (!want[k0 + q]) continue;
            out[0] = out[1] = out[2] = 0.0f;
            if (!texel[q]) continue;
            cube_blend(texel[q], GLOW_N, tx[q], ty[q], 1, out);
        }
    }
}

uint64_t sr_sky_serial(const sr_sky *sky) { return sky->serial; }

size_t sr_sky_star_count(const sr_sky *sky) {
    return sky && (sky->type == SKY_STARS || sky->type == SKY_CATALOGUE) ? sky->index.n : 0;
}

void sr_sky_star_at(const sr_sky *sky, size_t i, double dir[3], double *temperature, double *brightness) {
    const sky_star *s = &sky->index.stars[i];
    dir[0] = s->x;
    dir[1] = s->y;
    dir[2] = s->z;
    *temperature = s->temperature;
    *brightness = s->peak;
}

void sr_sky_sample(const sr_sky *sky, const double dir[3], float rgb[3]) {
    sr_sky_sample_footprint(sky, dir, NULL, rgb);
}

int sr_sky_draws_lines(const sr_sky *sky) {
    return sky && (sky->type == SKY_FOUR_COLOR || sky->type == SKY_GRID);
}

void sr_sky_sample_footprint(const sr_sky *sky, const double dir[3], const sr_sky_footprint *fp, float rgb[3]) {
    rgb[0] = rgb[1] = rgb[2] = 0.0f;
    if (!sky || !isfinite(dir[0]) || !isfinite(dir[1]) || !isfinite(dir[2])) return;
    if (sky->type == SKY_STARS || sky->type == SKY_CATALOGUE) {
        double acc[3] = {0.0, 0.0, 0.0};
        if (dir[0] == 0.0 && dir[1] == 0.0 && dir[2] == 0.0) return;
        double a, b;
        int face = cube_of(dir, &a, &b); /* once, for the glow and the star index */
        if (sky->glow) {
            float g[3];
            cube_sample(sky->glow, GLOW_N, face, a, b, g);
            acc[0] = g[0];
            acc[1] = g[1];
            acc[2] = g[2];
        }
        index_sample(&sky->index, dir, face, a, b, acc);
        for (int k = 0; k < 3; k++) rgb[k] = (float)clamp01(acc[k]);
        return;
    }
    double theta, phi, sin_theta;
    dir_angles(dir, &theta, &phi, &sin_theta);
    switch (sky->type) {
    case SKY_FOUR_COLOR:
        four_color_sample(theta, phi, sin_theta, fp, rgb);
        break;
    case SKY_GRID:
        grid_sample(theta, phi, sin_theta, fp, rgb);
        break;
    case SKY_IMAGE:
        image_sample(&sky->image, theta, phi, rgb);
        break;
    default:
        break;
    }
}
