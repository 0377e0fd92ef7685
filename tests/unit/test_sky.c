/* test_sky.c — the skies: what each shows where, and the sampler's contract
 * (deterministic, copies its input, black for nonsense). Expected values come
 * from each sky's definition in symray.h and sky.c's header, not from runs. */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "symray.h"

#define PI 3.14159265358979323846
#define DEG (PI / 180.0)

/* Unit direction at colatitude theta and longitude phi (degrees). */
static void dir_deg(double theta, double phi, double d[3]) {
    d[0] = sin(theta * DEG) * cos(phi * DEG);
    d[1] = sin(theta * DEG) * sin(phi * DEG);
    d[2] = cos(theta * DEG);
}

static void sample_deg(const sr_sky *s, double theta, double phi, float c[3]) {
    double d[3];
    dir_deg(theta, phi, d);
    sr_sky_sample(s, d, c);
}

static double lum(const float c[3]) { return (c[0] + c[1] + c[2]) / 3.0; }

static double dist(const float a[3], const float b[3]) {
    return sqrt((a[0] - b[0]) * (a[0] - b[0]) + (a[1] - b[1]) * (a[1] - b[1]) +
                (a[2] - b[2]) * (a[2] - b[2]));
}

/* A fixed stream of directions uniform on the sphere (for statistics). */
static void lcg_dir(uint64_t *st, double d[3]) {
    for (;;) {
        double v[3], r2 = 0.0;
        for (int k = 0; k < 3; k++) {
            *st = *st * 6364136223846793005u + 1442695040888963407u;
            v[k] = (double)(*st >> 11) * 0x1p-53 * 2.0 - 1.0;
            r2 += v[k] * v[k];
        }
        if (r2 > 1e-6 && r2 <= 1.0) {
            for (int k = 0; k < 3; k++) d[k] = v[k] / sqrt(r2);
            return;
        }
    }
}

/* Direction at angle a (deg) from unit p toward unit q (p != +-q). */
static void rotate_toward(const double p[3], const double q[3], double a, double d[3]) {
    double dot = p[0] * q[0] + p[1] * q[1] + p[2] * q[2], t[3], n = 0.0;
    for (int k = 0; k < 3; k++) {
        t[k] = q[k] - dot * p[k];
        n += t[k] * t[k];
    }
    n = sqrt(n);
    for (int k = 0; k < 3; k++) d[k] = cos(a * DEG) * p[k] + sin(a * DEG) * t[k] / n;
}

/* ------------------------------------------------------------ four-color */

/* Quadrants [0,90) red, [90,180) green, [180,270) blue, [270,360) yellow;
 * theta = 75 and odd multiples of 45 in phi are off the 30-degree net. */
TEST(four_color_quadrants_are_red_green_blue_yellow) {
    sr_sky *s = sr_sky_new_four_color();
    CHECK(s != NULL);
    float c[3];
    sample_deg(s, 75, 45, c); /* red */
    CHECK(c[0] > 0.6 && c[1] < 0.35 && c[2] < 0.35);
    sample_deg(s, 75, 135, c); /* green */
    CHECK(c[1] > 0.5 && c[0] < 0.35 && c[2] < 0.35);
    sample_deg(s, 75, 225, c); /* blue */
    CHECK(c[2] > 0.6 && c[0] < 0.4 && c[1] < 0.4);
    sample_deg(s, 75, 315, c); /* yellow */
    CHECK(c[0] > 0.6 && c[1] > 0.6 && c[2] < 0.35);
    sr_sky_free(s);
}

TEST(four_color_quadrants_differ_clearly) {
    sr_sky *s = sr_sky_new_four_color();
    float q[4][3];
    for (int i = 0; i < 4; i++) sample_deg(s, 105, 45 + 90 * i, q[i]);
    for (int i = 0; i < 4; i++)
        for (int j = i + 1; j < 4; j++) CHECK(dist(q[i], q[j]) > 0.5);
    sr_sky_free(s);
}

TEST(four_color_quadrant_changes_at_90_degrees) {
    sr_sky *s = sr_sky_new_four_color();
    float a[3], b[3];
    sample_deg(s, 75, 89.0, a);
    sample_deg(s, 75, 91.0, b);
    CHECK(a[0] > a[1] && a[0] > a[2]); /* still red */
    CHECK(b[1] > b[0] && b[1] > b[2]); /* already green */
    sr_sky_free(s);
}

/* The 30-degree net is faint: a line darkens its quadrant's colour without
 * changing its hue. */
TEST(four_color_net_is_faint_and_keeps_the_hue) {
    sr_sky *s = sr_sky_new_four_color();
    float line[3], cell[3];
    sample_deg(s, 60, 45, line); /* on the theta = 60 parallel */
    sample_deg(s, 75, 45, cell);
    CHECK(lum(line) < lum(cell) - 0.03);
    CHECK(lum(line) > 0.5 * lum(cell));
    CHECK(line[0] > line[1] && line[0] > line[2]);
    sample_deg(s, 75, 60, line); /* on the phi = 60 meridian */
    CHECK(lum(line) < lum(cell) - 0.03);
    sr_sky_free(s);
}

/* ------------------------------------------------------------------ grid */

TEST(grid_line_at_theta45_phi30) {
    sr_sky *s = sr_sky_new_grid();
    float c[3];
    sample_deg(s, 45, 30, c);
    CHECK(lum(c) > 0.6);
    sr_sky_free(s);
}

TEST(grid_dark_mid_cell) {
    sr_sky *s = sr_sky_new_grid();
    float c[3];
    sample_deg(s, 52.5, 37.5, c);
    CHECK(lum(c) < 0.06);
    sr_sky_free(s);
}

/* A line's ink at a sample, from the grid's colours: 0 on the background,
 * 1 on a plain line (not the equator or the prime meridian). */
static double grid_ink(const float c[3]) { return (lum(c) - 0.0297) / (0.8267 - 0.0297); }

static void sample_fp_deg(const sr_sky *s, double theta, double phi, double span, int n, float c[3]) {
    double d[3];
    dir_deg(theta, phi, d);
    const sr_sky_footprint fp = {span, span, n};
    sr_sky_sample_footprint(s, d, &fp, c);
}

/* The footprint rule (sr_sky_footprint): a line is one pixel wide, so a
 * sample whose pixel spans sigma of sky is all ink on the line, 3/4 ink a
 * quarter of a pixel off it and none a pixel away, whatever sigma (a deep
 * zoom's 1e-9 rad to a squeezed sky's 0.02 rad) and across parallels and
 * meridians (as arcs) alike. */
TEST(a_line_is_one_pixel_wide_whatever_the_pixel_spans_on_the_sky) {
    sr_sky *s = sr_sky_new_grid();
    const double spans[] = {1e-9, 1e-5, 2e-2}, thetas[] = {20, 52.5, 80};
    float c[3];
    for (int k = 0; k < 3; k++) {
        const double sg = spans[k] / DEG; /* in degrees */
        sample_fp_deg(s, 52.5, 37.5, spans[k], 1, c);
        CHECK_NEAR(grid_ink(c), 0.0, 1e-3); /* mid-cell */
        for (int i = 0; i < 3; i++) {
            const double st = sin(thetas[i] * DEG);
            const double off[3] = {0, 0.25, 1.0}, want[3] = {1, 0.75, 0};
            for (int j = 0; j < 3; j++) {
                sample_fp_deg(s, 45 + off[j] * sg, 37.5, spans[k], 1, c); /* across the theta = 45 parallel */
                CHECK_NEAR(grid_ink(c), want[j], 2e-3);
                sample_fp_deg(s, thetas[i], 30 + off[j] * sg / st, spans[k], 1, c); /* across the phi = 30 meridian */
                CHECK_NEAR(grid_ink(c), want[j], 2e-3);
            }
        }
    }
    sr_sky_free(s);
}

/* Pixels a span apart across a line hold one pixel of ink between them,
 * wherever the line falls among them: never a gap (a dot) and never a
 * smear, at samples = 1 and 3. */
TEST(pixels_across_a_line_hold_one_pixel_of_ink_wherever_it_falls) {
    sr_sky *s = sr_sky_new_grid();
    const double span = 1e-3, sg = span / DEG;
    const int ns[] = {1, 3};
    for (int m = 0; m < 2; m++) {
        const int n = ns[m];
        for (double phase = 0; phase < 1; phase += 0.15) {
            double sum = 0, most = 0;
            for (int k = -3; k <= 3; k++) { /* pixel k: its n samples across the line */
                double pixel = 0;
                for (int a = 0; a < n; a++) {
                    float c[3];
                    sample_fp_deg(s, 45 + (k + phase + (a + 0.5) / n - 0.5) * sg, 37.5, span, n, c);
                    pixel += grid_ink(c) / n;
                }
                sum += pixel;
                most = pixel > most ? pixel : most;
            }
            CHECK_NEAR(sum, 1.0, 3e-3);
            CHECK(most >= 0.5 - 1e-3);
        }
    }
    sr_sky_free(s);
}

/* Zoomed in, a line stays a pixel wide: a sample a few pixels off the
 * equator is the plain background, however close to it on the sky (a
 * fixed 0.3 deg line filled a deep rung's whole view). */
TEST(a_line_never_inks_a_sample_it_does_not_cross) {
    sr_sky *s = sr_sky_new_grid(), *f = sr_sky_new_four_color();
    float c[3], plain[3];
    sample_fp_deg(s, 90 + 3e-9 / DEG, 37.5, 1e-9, 1, c);
    CHECK_NEAR(lum(c), 0.0297, 1e-4);
    sample_fp_deg(f, 75, 315, 1e-9, 1, plain);
    sample_fp_deg(f, 90 + 3e-9 / DEG, 315, 1e-9, 1, c);
    CHECK(dist(c, plain) < 1e-6); /* the yellow quadrant's own colour */
    sr_sky_free(s);
    sr_sky_free(f);
}

/* Where a pixel spans many cells, a sample is the net's mean ink (the
 * parallels 2h / spacing, h = spacing / 20: 0.1; the meridians, closer
 * toward the poles, 0.1 / sin theta; the two joined), not whatever line or
 * cell a point would have hit; and a four-colour sample the mean of the
 * quadrants it spans. */
TEST(a_pixel_spanning_many_cells_sees_their_average) {
    sr_sky *s = sr_sky_new_grid(), *f = sr_sky_new_four_color();
    const double thetas[] = {50, 62, 71.3}, phis[] = {37.5, 100, 211};
    for (int i = 0; i < 3; i++) {
        float c[3];
        sample_fp_deg(s, thetas[i], phis[i], 20 * 15 * DEG, 1, c);
        const double a = 0.1, b = 0.1 / sin(thetas[i] * DEG);
        CHECK_NEAR(grid_ink(c), a + b - a * b, 0.015);
    }
    float mean[3], half[3], red[3], green[3];
    sample_fp_deg(f, 75, 45, 1e-6, 1, red);
    sample_fp_deg(f, 75, 135, 1e-6, 1, green);
    sample_fp_deg(f, 75, 90 + 1e-7, 1e-6 * 0.9, 1, half); /* a box across the red-green edge, off the 75 parallel */
    for (int k = 0; k < 3; k++) /* nearly half each, less the meridian's own ink */
        CHECK(half[k] > 0.5 * (red[k] + green[k]) * 0.6 && half[k] < 0.5 * (red[k] + green[k]) + 1e-6);
    sample_fp_deg(f, 75, 10, 4 * PI, 1, mean);
    CHECK_NEAR(mean[0], 0.25 * (0.86 + 0.16 + 0.17 + 0.96) * (1 - 0.30 * (0.1 + 0.1 / sin(75 * DEG) - 0.01 / sin(75 * DEG))), 0.01); /* the quadrants' mean, inked */
    sr_sky_free(s);
    sr_sky_free(f);
}

/* sr_sky_sample draws a line sky as a pixel of SR_SKY_POINT_FOOTPRINT sees it. */
TEST(sr_sky_sample_is_the_point_footprint) {
    sr_sky *s = sr_sky_new_grid();
    for (double th = 44.9; th < 45.1; th += 0.013) {
        float a[3], b[3], c[3];
        double d[3];
        dir_deg(th, 37.5, d);
        sr_sky_sample(s, d, a);
        sr_sky_sample_footprint(s, d, NULL, b);
        sample_fp_deg(s, th, 37.5, SR_SKY_POINT_FOOTPRINT, 1, c);
        CHECK(memcmp(a, b, sizeof a) == 0 && memcmp(a, c, sizeof a) == 0);
    }
    sr_sky_free(s);
}

TEST(grid_equator_and_prime_meridian_have_their_own_colours) {
    sr_sky *s = sr_sky_new_grid();
    float line[3], equator[3], meridian[3];
    sample_deg(s, 45, 37.5, line);
    sample_deg(s, 90, 37.5, equator);
    sample_deg(s, 52.5, 0, meridian);
    CHECK(lum(equator) > 0.4 && lum(meridian) > 0.4);
    CHECK(dist(line, equator) > 0.3);
    CHECK(dist(line, meridian) > 0.3);
    CHECK(dist(equator, meridian) > 0.3);
    float antimeridian[3];
    sample_deg(s, 52.5, 180, antimeridian); /* an ordinary line */
    CHECK(dist(antimeridian, line) < 0.05);
    sr_sky_free(s);
}

/* ----------------------------------------------------------------- image */

/* 4x2 image, two colours per half and row: top A A B B, bottom C C D D.
 * u = 1 - phi/360: phi = 90 is u = 0.75 (right half), phi = 270 is u = 0.25;
 * v = theta/180: theta = 0 is the top row. */
static const float IMG_A[3] = {1, 0, 0}, IMG_B[3] = {0, 1, 0}, IMG_C[3] = {0, 0, 1},
                   IMG_D[3] = {1, 1, 0};

static sr_sky *two_by_half_image(void) {
    float px[2 * 4 * 3];
    for (int i = 0; i < 4; i++) {
        memcpy(px + i * 3, i < 2 ? IMG_A : IMG_B, sizeof IMG_A);
        memcpy(px + (4 + i) * 3, i < 2 ? IMG_C : IMG_D, sizeof IMG_A);
    }
    return sr_sky_new_image(px, 4, 2);
}

TEST(image_phi90_samples_u075_and_theta0_the_top_row) {
    sr_sky *s = two_by_half_image();
    CHECK(s != NULL);
    float c[3];
    sample_deg(s, 1e-9, 90, c);
    CHECK(dist(c, IMG_B) < 1e-6);
    sample_deg(s, 180 - 1e-9, 90, c);
    CHECK(dist(c, IMG_D) < 1e-6);
    sample_deg(s, 1e-9, 270, c);
    CHECK(dist(c, IMG_A) < 1e-6);
    sample_deg(s, 180 - 1e-9, 270, c);
    CHECK(dist(c, IMG_C) < 1e-6);
    sr_sky_free(s);
}

/* Texel i is centred at u = (i + 1/2) / w: halfway between texels 0 and 1
 * (u = 0.25, phi = 270) is their mean; at texel 0's centre (u = 0.125,
 * phi = 315) it is texel 0. */
TEST(image_bilinear_midpoint_is_the_mean) {
    const float t0[3] = {0.2f, 0.4f, 0.6f}, t1[3] = {0.6f, 0.0f, 1.0f};
    float px[4 * 3] = {0};
    memcpy(px, t0, sizeof t0);
    memcpy(px + 3, t1, sizeof t1);
    sr_sky *s = sr_sky_new_image(px, 4, 1);
    float c[3];
    sample_deg(s, 90, 270, c);
    CHECK_NEAR(c[0], 0.4, 1e-6);
    CHECK_NEAR(c[1], 0.2, 1e-6);
    CHECK_NEAR(c[2], 0.8, 1e-6);
    sample_deg(s, 90, 315, c);
    CHECK(dist(c, t0) < 1e-6);
    sr_sky_free(s);
}

/* phi = 0 is u = 1 = u = 0: the seam between the last and first columns. */
TEST(image_wraps_across_phi_zero) {
    float px[4 * 3] = {0};
    px[0] = 1.0f;     /* texel 0 red */
    px[3 * 3 + 2] = 1.0f; /* texel 3 blue */
    sr_sky *s = sr_sky_new_image(px, 4, 1);
    float c[3];
    sample_deg(s, 90, 0, c);
    CHECK_NEAR(c[0], 0.5, 1e-6);
    CHECK_NEAR(c[2], 0.5, 1e-6);
    sr_sky_free(s);
}

TEST(image_copies_its_pixels) {
    float px[4 * 3];
    for (int i = 0; i < 12; i++) px[i] = 0.25f;
    sr_sky *s = sr_sky_new_image(px, 4, 1);
    for (int i = 0; i < 12; i++) px[i] = 1.0f;
    float c[3];
    sample_deg(s, 90, 10, c);
    CHECK_NEAR(c[1], 0.25, 1e-7);
    sr_sky_free(s);
}

TEST(image_refuses_no_pixels) {
    float px[3] = {0};
    CHECK(sr_sky_new_image(NULL, 4, 1) == NULL);
    CHECK(sr_sky_new_image(px, 0, 1) == NULL);
    CHECK(sr_sky_new_image(px, 1, -1) == NULL);
}

/* ----------------------------------------------------------------- stars */

TEST(stars_are_deterministic) {
    sr_sky *a = sr_sky_new_stars(), *b = sr_sky_new_stars();
    CHECK(a != NULL && b != NULL);
    uint64_t st = 7;
    int same = 1;
    for (int i = 0; i < 200000; i++) {
        double d[3];
        float ca[3], cb[3];
        lcg_dir(&st, d);
        sr_sky_sample(a, d, ca);
        sr_sky_sample(b, d, cb);
        if (memcmp(ca, cb, sizeof ca) != 0) same = 0;
    }
    CHECK(same);
    sr_sky_free(a);
    sr_sky_free(b);
}

/* A night sky: mostly dark, some bright points. ~20000 discs of 0.18 deg
 * radius cover ~5 % of the sphere (the glow some more); the ~100 stars above
 * 3rd magnitude exceed 0.5 over ~0.02 deg^2 each: ~50 hits in 10^6. */
TEST(stars_are_mostly_dark_with_bright_points) {
    sr_sky *s = sr_sky_new_stars();
    uint64_t st = 11;
    int n = 1000000, dark = 0, bright = 0, in_range = 1;
    for (int i = 0; i < n; i++) {
        double d[3];
        float c[3];
        lcg_dir(&st, d);
        sr_sky_sample(s, d, c);
        for (int k = 0; k < 3; k++)
            if (!(c[k] >= 0.0f && c[k] <= 1.0f)) in_range = 0;
        if (lum(c) < 0.05) dark++;
        if (c[0] > 0.5 || c[1] > 0.5 || c[2] > 0.5) bright++;
    }
    CHECK(in_range);
    CHECK(dark > 0.7 * n);
    CHECK(bright > 10);
    CHECK(bright < 0.001 * n);
    sr_sky_free(s);
}

/* The Milky Way follows the galactic plane (IAU J2000: north pole at
 * RA 192.859, Dec +27.128; centre at RA 266.405, Dec -28.936). */
TEST(stars_band_is_brighter_than_far_from_it) {
    sr_sky *s = sr_sky_new_stars();
    double pole[3], centre[3];
    dir_deg(90 - 27.12825, 192.85948, pole);
    dir_deg(90 + 28.93617, 266.40510, centre);
    double band = 0.0, far = 0.0;
    int n = 3600;
    for (int i = 0; i < n; i++) {
        /* Along the plane: the centre rotated about the pole by l. */
        double l = 360.0 * i / n, cl = cos(l * DEG), sl = sin(l * DEG), d[3], x[3];
        x[0] = pole[1] * centre[2] - pole[2] * centre[1];
        x[1] = pole[2] * centre[0] - pole[0] * centre[2];
        x[2] = pole[0] * centre[1] - pole[1] * centre[0];
        for (int k = 0; k < 3; k++) d[k] = cl * centre[k] + sl * x[k];
        float c[3];
        sr_sky_sample(s, d, c);
        band += lum(c);
        /* 70 degrees off the plane, toward the pole. */
        double e[3];
        rotate_toward(d, pole, 70.0, e);
        sr_sky_sample(s, e, c);
        far += lum(c);
    }
    CHECK(band > 3.0 * far);
    CHECK(band / n > 0.01);
    sr_sky_free(s);
}

/* ------------------------------------------------------------- catalogue */

TEST(catalogue_star_is_bright_at_its_direction) {
    sr_star star = {60 * DEG, 100 * DEG, 1.0f};
    sr_sky *s = sr_sky_new_catalogue(&star, 1);
    CHECK(s != NULL);
    float c[3];
    sample_deg(s, 60, 100, c);
    CHECK(lum(c) > 0.9); /* a first-magnitude star is at full brightness */
    sr_sky_free(s);
}

TEST(catalogue_is_black_one_degree_from_the_star) {
    sr_star star = {60 * DEG, 100 * DEG, -1.5f};
    sr_sky *s = sr_sky_new_catalogue(&star, 1);
    float c[3];
    sample_deg(s, 61, 100, c);
    CHECK(c[0] == 0.0f && c[1] == 0.0f && c[2] == 0.0f);
    sample_deg(s, 60, 102, c); /* 1 deg of arc at sin 60 */
    CHECK(c[0] == 0.0f && c[1] == 0.0f && c[2] == 0.0f);
    sr_sky_free(s);
}

/* Points of ~0.1-0.2 deg radius: lit 0.05 deg out, dark 0.3 deg out. */
TEST(catalogue_star_has_a_small_fixed_radius) {
    sr_star star = {90 * DEG, 10 * DEG, 3.0f};
    sr_sky *s = sr_sky_new_catalogue(&star, 1);
    float centre[3], near[3], out[3];
    sample_deg(s, 90, 10, centre);
    sample_deg(s, 90.05, 10, near);
    sample_deg(s, 90.3, 10, out);
    CHECK(lum(near) > 0.5 * lum(centre));
    CHECK(lum(near) < lum(centre));
    CHECK(lum(out) == 0.0);
    sr_sky_free(s);
}

TEST(catalogue_brighter_magnitude_is_brighter) {
    sr_star stars[2] = {{90 * DEG, 10 * DEG, 2.0f}, {90 * DEG, 50 * DEG, 5.0f}};
    sr_sky *s = sr_sky_new_catalogue(stars, 2);
    float a[3], b[3];
    sample_deg(s, 90, 10, a);
    sample_deg(s, 90, 50, b);
    CHECK(lum(a) > lum(b));
    CHECK(lum(b) > 0.0);
    sr_sky_free(s);
}

/* The profile is round: equal brightness 0.1 deg either side of phi = 0. */
TEST(catalogue_star_on_the_phi_seam_is_whole) {
    sr_star star = {90 * DEG, 359.95 * DEG, 2.0f};
    sr_sky *s = sr_sky_new_catalogue(&star, 1);
    float across[3], same_side[3];
    sample_deg(s, 90, 0.05, across);
    sample_deg(s, 90, 359.85, same_side);
    CHECK(lum(across) > 0.05);
    CHECK_NEAR(lum(across), lum(same_side), 1e-3);
    sr_sky_free(s);
}

TEST(catalogue_star_at_the_pole_is_seen_from_every_longitude) {
    sr_star star = {0.0, 0.0, 2.0f};
    sr_sky *s = sr_sky_new_catalogue(&star, 1);
    float first[3], c[3];
    sample_deg(s, 0.1, 0, first);
    CHECK(lum(first) > 0.05);
    for (int phi = 7; phi < 360; phi += 7) {
        sample_deg(s, 0.1, phi, c);
        CHECK_NEAR(lum(c), lum(first), 1e-3);
    }
    sr_sky_free(s);
}

TEST(catalogue_copies_its_stars) {
    sr_star star = {90 * DEG, 10 * DEG, 2.0f};
    sr_sky *s = sr_sky_new_catalogue(&star, 1);
    star.phi = 200 * DEG;
    float c[3];
    sample_deg(s, 90, 10, c);
    CHECK(lum(c) > 0.3);
    sr_sky_free(s);
}

TEST(catalogue_may_be_empty) {
    sr_sky *s = sr_sky_new_catalogue(NULL, 0);
    CHECK(s != NULL);
    float c[3] = {1, 1, 1};
    sample_deg(s, 30, 30, c);
    CHECK(c[0] == 0.0f && c[1] == 0.0f && c[2] == 0.0f);
    sr_sky_free(s);
    CHECK(sr_sky_new_catalogue(NULL, 3) == NULL);
}

/* ----------------------------------------------------------------- misc */

TEST(free_null_is_a_no_op) { sr_sky_free(NULL); }

TEST(non_finite_direction_samples_black) {
    sr_sky *skies[3] = {sr_sky_new_four_color(), sr_sky_new_grid(), sr_sky_new_stars()};
    double bad[3] = {NAN, 0.0, 1.0}, zero[3] = {0.0, 0.0, 0.0};
    for (int i = 0; i < 3; i++) {
        float c[3] = {1, 1, 1};
        sr_sky_sample(skies[i], bad, c);
        CHECK(c[0] == 0.0f && c[1] == 0.0f && c[2] == 0.0f);
        sr_sky_sample(skies[i], zero, c); /* any colour, but finite */
        CHECK(isfinite(c[0]) && isfinite(c[1]) && isfinite(c[2]));
        sr_sky_free(skies[i]);
    }
}

/* The render reads the glow under point stars a batch at a time; every
 * colour must be the one-by-one read's, bit for bit: across face edges and
 * corners, at the texture's borders, for directions it must refuse, and
 * where want is clear the colour is left alone. */
TEST(the_glow_read_in_batches_is_the_glow_read_one_by_one) {
    sr_sky *skies[2] = {sr_sky_new_stars(), sr_sky_new_four_color()};
    enum { N = 1000 };
    static double d[N][3];
    static float one[N][3], batch[N][3];
    unsigned char want[N];
    uint64_t st = 11;
    for (int i = 0; i < N; i++) {
        lcg_dir(&st, d[i]);
        want[i] = i % 7 != 3;
    }
    const double s = sqrt(1.0 / 3.0), h = sqrt(0.5);
    const double special[][3] = {{1, 0, 0}, {0, -1, 0}, {0, 0, 1}, {s, s, s}, {-s, s, -s}, {h, h, 0},
                                 {0, -h, h}, {h, 1e-17, -h}, {NAN, 0, 1}, {INFINITY, 0, 0}, {0, 0, 0}};
    for (size_t i = 0; i < sizeof special / sizeof *special; i++)
        memcpy(d[i], special[i], sizeof d[i]);
    for (int k = 0; k < 2; k++) {
        int same = 1;
        for (int i = 0; i < N; i++) {
            for (int c = 0; c < 3; c++) one[i][c] = batch[i][c] = -7.0f;
            if (want[i]) sr_sky_sample_diffuse(skies[k], d[i], one[i]);
        }
        sr_sky_sample_diffuse_batch(skies[k], 37, d, want, batch); /* a short batch, then the rest */
        sr_sky_sample_diffuse_batch(skies[k], N - 37, d + 37, want + 37, batch + 37);
        for (int i = 0; i < N; i++)
            if (memcmp(one[i], batch[i], sizeof one[i]) != 0) same = 0;
        CHECK(same);
        CHECK(batch[3][0] == -7.0f); /* want[3] is clear */
        sr_sky_free(skies[k]);
    }
}

int main(void) {
    RUN(four_color_quadrants_are_red_green_blue_yellow);
    RUN(four_color_quadrants_differ_clearly);
    RUN(four_color_quadrant_changes_at_90_degrees);
    RUN(four_color_net_is_faint_and_keeps_the_hue);
    RUN(grid_line_at_theta45_phi30);
    RUN(grid_dark_mid_cell);
    RUN(a_line_is_one_pixel_wide_whatever_the_pixel_spans_on_the_sky);
    RUN(pixels_across_a_line_hold_one_pixel_of_ink_wherever_it_falls);
    RUN(a_line_never_inks_a_sample_it_does_not_cross);
    RUN(a_pixel_spanning_many_cells_sees_their_average);
    RUN(sr_sky_sample_is_the_point_footprint);
    RUN(grid_equator_and_prime_meridian_have_their_own_colours);
    RUN(image_phi90_samples_u075_and_theta0_the_top_row);
    RUN(image_bilinear_midpoint_is_the_mean);
    RUN(image_wraps_across_phi_zero);
    RUN(image_copies_its_pixels);
    RUN(image_refuses_no_pixels);
    RUN(stars_are_deterministic);
    RUN(stars_are_mostly_dark_with_bright_points);
    RUN(stars_band_is_brighter_than_far_from_it);
    RUN(catalogue_star_is_bright_at_its_direction);
    RUN(catalogue_is_black_one_degree_from_the_star);
    RUN(catalogue_star_has_a_small_fixed_radius);
    RUN(catalogue_brighter_magnitude_is_brighter);
    RUN(catalogue_star_on_the_phi_seam_is_whole);
    RUN(catalogue_star_at_the_pole_is_seen_from_every_longitude);
    RUN(catalogue_copies_its_stars);
    RUN(catalogue_may_be_empty);
    RUN(free_null_is_a_no_op);
    RUN(non_finite_direction_samples_black);
    RUN(the_glow_read_in_batches_is_the_glow_read_one_by_one);
    return CHECK_EXIT();
}
