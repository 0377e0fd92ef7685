/* test_diagnostics.c — the per-pixel diagnostic outputs steps, hamiltonian,
 * error and status: each renders direct and says why; the scales decode
 * (from the legend's definition in symray.h: lo, hi, bands per decade and
 * the band colours) to what physics and `exact` say about the same pixels;
 * the status map shows each fate's colour; the bytes are the same on any
 * thread count. Pixels in the legend strip (the bottom rows) are not read.
 */
#include <math.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "rays.h"
#include "symray_io.h"

static sr_scene scene_of(int width, int height, sr_output output)
{
    sr_scene s;
    sr_scene_defaults(&s);
    s.camera.width = width;
    s.camera.height = height;
    s.camera.fov = 40;
    s.sky.radius = 50;
    s.output = output;
    return s;
}

static uint8_t *render(const sr_scene *s, int threads, sr_render_stats *st)
{
    uint8_t *px = malloc((size_t)s->camera.width * s->camera.height * 3);
    CHECK(px != NULL);
    if (!px)
        return NULL;
    sr_render_control ctl = {.threads = threads};
    sr_render_stats local;
    sr_error err = {0};
    sr_status rc = sr_render(s, NULL, px, &ctl, st ? st : &local, &err);
    if (rc != SR_OK)
        fprintf(stderr, "render: %s\n", err.message);
    CHECK(rc == SR_OK);
    return px;
}

static const uint8_t *at(const uint8_t *px, const sr_scene *s, int i, int j)
{
    return px + 3 * ((size_t)j * s->camera.width + i);
}

/* The log scale as symray.h defines it: lo, bands per decade, bands. */
typedef struct {
    double lo;
    int m, n;
} scale;

static scale scale_for(sr_output o)
{
    switch (o) {
    case SR_OUTPUT_STEPS: return (scale){SR_DIAG_STEPS_LO, SR_DIAG_STEPS_PER_DECADE, 60};
    case SR_OUTPUT_HAMILTONIAN: return (scale){SR_DIAG_H_LO, SR_DIAG_H_PER_DECADE, 32};
    default: return (scale){SR_DIAG_ERROR_LO, SR_DIAG_ERROR_PER_DECADE, 32};
    }
}

/* The band whose legend colour a pixel shows; -1 if none (black, grey, ...). */
static int decode(const uint8_t *p, const scale *sc)
{
    for (int k = 0; k < sc->n; k++) {
        uint8_t c[3];
        sr_diag_band_colour(k, sc->n, c);
        if (memcmp(c, p, 3) == 0)
            return k;
    }
    return -1;
}

/* Where v lies on the scale, as a real band coordinate m log10(v / lo). */
static double band_coordinate(double v, const scale *sc)
{
    return sc->m * log10(v / sc->lo);
}

static int is_black(const uint8_t *p)
{
    return p[0] == 0 && p[1] == 0 && p[2] == 0;
}

static sr_ray_setup pixel_setup(const sr_scene *s, const sr_camera *cam, int i, int j)
{
    sr_ray_setup su = {.rg = s->rg, .sky_radius = s->sky.radius};
    memcpy(su.position, cam->position, sizeof su.position);
    sr_camera_direction(cam, i + 0.5, j + 0.5, su.direction);
    return su;
}

static const sr_output DIAGS[] = {SR_OUTPUT_STEPS, SR_OUTPUT_HAMILTONIAN, SR_OUTPUT_ERROR, SR_OUTPUT_STATUS};
static const char *const DIAG_NAMES[] = {"steps", "hamiltonian", "error", "status"};

TEST(each_diagnostic_output_is_a_scene_field_and_renders_direct_saying_why)
{
    for (int k = 0; k < 4; k++) {
        char doc[64];
        snprintf(doc, sizeof doc, "{\"output\": \"%s\"}", DIAG_NAMES[k]);
        sr_scene s;
        sr_error err = {0};
        sr_scene_defaults(&s);
        CHECK(sr_scene_from_json(doc, strlen(doc), &s, &err) == SR_OK);
        CHECK(s.output == DIAGS[k]);
        CHECK(strcmp(sr_output_name(s.output), DIAG_NAMES[k]) == 0);
        CHECK(s.mode == SR_MODE_TABLE); /* the default, which these outputs cannot use */
        const char *why = NULL;
        CHECK(sr_scene_effective_mode(&s, &why) == SR_MODE_DIRECT && why && strstr(why, "output"));
        s.camera.width = 16;
        s.camera.height = 12;
        sr_render_stats st;
        free(render(&s, 2, &st));
        CHECK(st.mode == SR_MODE_DIRECT);
        CHECK(st.mode_reason != NULL && strstr(st.mode_reason, "output") != NULL);
        CHECK(st.rays == st.samples); /* every sample traced, no table */
        CHECK(isnan(st.table_error) && st.table_nodes == 0);
    }
}

TEST(the_steps_map_is_the_floor_colour_without_a_hole)
{
    sr_scene s = scene_of(32, 24, SR_OUTPUT_STEPS);
    s.rg = 0; /* straight lines need no steps */
    uint8_t *px = render(&s, 2, NULL);
    scale sc = scale_for(SR_OUTPUT_STEPS);
    for (int j = 0; px && j < 12; j++)
        for (int i = 0; i < 32; i++)
            CHECK(decode(at(px, &s, i, j), &sc) == 0);
    free(px);
}

/* Rays closer to the shadow's edge pass closer to the hole, where the
 * hybrid policy's steps are smallest, and wind longer around the photon
 * sphere, so on the centre row the steps grow toward the edge (by about a
 * third from the border in, more than one band of 10^0.1); the shadow is black. */
TEST(the_steps_map_grows_toward_the_shadow_edge)
{
    sr_scene s = scene_of(96, 72, SR_OUTPUT_STEPS);
    uint8_t *px = render(&s, 2, NULL); /* the default integrator: hybrid steps, fine near the hole */
    scale sc = scale_for(SR_OUTPUT_STEPS);
    int j = 36, last = -1, first = -1, edge = -1;
    CHECK(px && is_black(at(px, &s, 48, j)));
    for (int i = 95; px && i >= 48; i--) { /* from the right border inward */
        const uint8_t *p = at(px, &s, i, j);
        if (is_black(p))
            break;
        int k = decode(p, &sc);
        CHECK(k >= 0);
        if (first < 0)
            first = k;
        CHECK(k >= last); /* never fewer steps closer to the edge */
        last = k;
        edge = i;
    }
    CHECK(edge > 48 && last > first);
    free(px);
}

/* A coarser step leaves H further from 0 (RK4's error ~ tau^4): every
 * pixel outside the shadow is in a higher band at tau 0.5 than at 0.05. */
TEST(the_hamiltonian_map_is_brighter_for_a_coarse_tau)
{
    sr_scene fine = scene_of(48, 36, SR_OUTPUT_HAMILTONIAN);
    fine.integrator.method = sr_method_find("rk4");
    fine.integrator.step = SR_STEP_FIXED;
    fine.integrator.tau = 0.05;
    sr_scene coarse = fine;
    coarse.integrator.tau = 0.5;
    uint8_t *a = render(&fine, 2, NULL), *b = render(&coarse, 2, NULL);
    scale sc = scale_for(SR_OUTPUT_HAMILTONIAN);
    int compared = 0;
    for (int j = 0; a && b && j < 24; j++)
        for (int i = 0; i < 48; i++) {
            int kf = decode(at(a, &fine, i, j), &sc), kc = decode(at(b, &coarse, i, j), &sc);
            if (kf < 0 || kc < 0)
                continue; /* shadow */
            CHECK(kc > kf);
            compared++;
        }
    CHECK(compared > 500);
    free(a);
    free(b);
}

/* The error map's band on a few pixels against the angle between the
 * method's sky point and the one the closed form gives for the same ray,
 * worked out here from the geometry (b = r0 sin(psi) / sqrt(1 - rg/r0)). */
TEST(the_error_map_bands_agree_with_exact_on_sample_pixels)
{
    sr_scene s = scene_of(64, 48, SR_OUTPUT_ERROR);
    s.integrator.method = sr_method_find("rk4");
    s.integrator.step = SR_STEP_FIXED;
    s.integrator.tau = 0.3;
    uint8_t *px = render(&s, 2, NULL);
    sr_camera cam;
    CHECK(sr_camera_from_scene(&s, &cam, NULL) == SR_OK);
    scale sc = scale_for(SR_OUTPUT_ERROR);
    /* the shadow's radius is about 22 px around (32, 24); rows >= 36 are the legend's */
    const int pixels[][2] = {{63, 24}, {58, 24}, {56, 24}, {55, 24}, {5, 5}, {60, 3}, {32, 1}, {2, 30}};
    int checked = 0;
    for (size_t q = 0; px && q < sizeof pixels / sizeof pixels[0]; q++) {
        int i = pixels[q][0], j = pixels[q][1];
        sr_ray_setup su = pixel_setup(&s, &cam, i, j);
        sr_ray_result r;
        CHECK(sr_trace_ray(&s.integrator, &su, &r, NULL, NULL, NULL) == SR_OK);
        if (r.status != SR_RAY_ESCAPED)
            continue;
        double r0 = s.observer.r, e1[3], d[3], e2[3], dn = 0, nr = 0, np = 0;
        for (int k = 0; k < 3; k++)
            dn += su.direction[k] * su.direction[k];
        for (int k = 0; k < 3; k++) {
            e1[k] = su.position[k] / r0;
            d[k] = su.direction[k] / sqrt(dn);
            nr += d[k] * e1[k];
        }
        for (int k = 0; k < 3; k++) {
            e2[k] = d[k] - nr * e1[k];
            np += e2[k] * e2[k];
        }
        np = sqrt(np);
        double swept;
        CHECK(sr_exact_swept(s.rg, r0, s.sky.radius, r0 * np / sqrt(1 - s.rg / r0), nr >= 0, &swept) ==
              SR_RAY_ESCAPED);
        double want[3];
        for (int k = 0; k < 3; k++)
            want[k] = cos(swept) * e1[k] + sin(swept) * e2[k] / np;
        double e = angle_between(want, r.sky);
        double x = band_coordinate(e, &sc);
        int k = decode(at(px, &s, i, j), &sc);
        int expect = e < sc.lo ? 0 : x >= sc.n ? sc.n - 1 : (int)floor(x);
        /* a value within 1e-6 of a band edge may fall either side */
        CHECK(k == expect || (fabs(x - round(x)) < 1e-6 && abs(k - expect) == 1));
        if (k != expect)
            fprintf(stderr, "pixel (%d, %d): error %.3g, band %d, want %d\n", i, j, e, k, expect);
        checked++;
    }
    CHECK(checked >= 5);
    /* the shadow's centre is black */
    CHECK(px && is_black(at(px, &s, 32, 24)));
    free(px);
}

/* Supersampled: the pixel shows the largest of its samples' errors. */
TEST(the_error_map_shows_the_worst_sample_of_a_pixel)
{
    sr_scene s = scene_of(32, 24, SR_OUTPUT_ERROR);
    s.integrator.method = sr_method_find("rk4");
    s.integrator.step = SR_STEP_FIXED;
    s.integrator.tau = 0.3;
    s.camera.samples = 3;
    uint8_t *px = render(&s, 2, NULL);
    sr_camera cam;
    CHECK(sr_camera_from_scene(&s, &cam, NULL) == SR_OK);
    scale sc = scale_for(SR_OUTPUT_ERROR);
    sr_integration ex;
    sr_integration_defaults(&ex);
    ex.method = sr_method_find("exact");
    int i = 31, j = 6; /* outside the shadow (radius ~11 px around (16, 12)): every sample escapes */
    double worst = 0;
    for (int a = 0; a < 3; a++)
        for (int b = 0; b < 3; b++) {
            sr_ray_setup su = {.rg = s.rg, .sky_radius = s.sky.radius};
            memcpy(su.position, cam.position, sizeof su.position);
            sr_camera_direction(&cam, i + (b + 0.5) / 3, j + (a + 0.5) / 3, su.direction);
            sr_ray_result r, e;
            CHECK(sr_trace_ray(&s.integrator, &su, &r, NULL, NULL, NULL) == SR_OK);
            CHECK(sr_trace_ray(&ex, &su, &e, NULL, NULL, NULL) == SR_OK);
            CHECK(r.status == SR_RAY_ESCAPED && e.status == SR_RAY_ESCAPED);
            double d = angle_between(r.sky, e.sky);
            worst = d > worst ? d : worst;
        }
    double x = band_coordinate(worst, &sc);
    int k = px ? decode(at(px, &s, i, j), &sc) : -2;
    CHECK(k == (int)floor(x) || (fabs(x - round(x)) < 1e-6 && abs(k - (int)floor(x)) == 1));
    free(px);
}

/* The status map: the shadow's centre is captured (photon-sphere, black);
 * the global frame seen from near a pole with a coarse step fails rays at
 * the pole, and each checked pixel shows its traced ray's reason's colour. */
TEST(the_status_map_colours_captured_and_failed_rays)
{
    sr_scene s = scene_of(32, 32, SR_OUTPUT_STATUS);
    uint8_t *px = render(&s, 2, NULL);
    uint8_t cap[3], sky[3];
    sr_status_colour(SR_REASON_PHOTON_SPHERE, cap);
    sr_status_colour(SR_REASON_SKY, sky);
    CHECK(cap[0] == 0 && cap[1] == 0 && cap[2] == 0); /* the header: photon-sphere is black */
    CHECK(px && memcmp(at(px, &s, 16, 16), cap, 3) == 0);
    CHECK(px && memcmp(at(px, &s, 31, 0), sky, 3) == 0); /* a corner sees the sky at R = 50 */
    free(px);

    sr_scene g = scene_of(32, 32, SR_OUTPUT_STATUS);
    g.integrator.method = sr_method_find("rk4");
    g.integrator.frame = SR_FRAME_GLOBAL;
    g.integrator.step = SR_STEP_FIXED;
    g.integrator.tau = 2;
    g.observer.theta = 2; /* 2 degrees from the +z axis */
    g.camera.fov = 60;
    sr_render_stats st;
    px = render(&g, 2, &st);
    CHECK(st.failed > 0);
    sr_camera cam;
    CHECK(sr_camera_from_scene(&g, &cam, NULL) == SR_OK);
    uint8_t pole[3], black[3] = {0, 0, 0};
    sr_status_colour(SR_REASON_POLE, pole);
    CHECK(memcmp(pole, black, 3) != 0 && memcmp(pole, sky, 3) != 0);
    int poles = 0;
    for (int j = 0; px && j < 18; j++) /* rows >= 20 are the legend's */
        for (int i = 0; i < 32; i++) {
            sr_ray_setup su = pixel_setup(&g, &cam, i, j);
            sr_ray_result r;
            CHECK(sr_trace_ray(&g.integrator, &su, &r, NULL, NULL, NULL) == SR_OK);
            uint8_t want[3];
            sr_status_colour(r.reason, want);
            CHECK(memcmp(at(px, &g, i, j), want, 3) == 0);
            poles += r.status == SR_RAY_FAILED && r.reason == SR_REASON_POLE;
        }
    CHECK(poles > 0);
    free(px);
}

/* A pixel straddling the shadow's edge shows its worst sample: captured
 * outranks escaped. */
TEST(the_status_map_shows_the_worst_sample_of_a_pixel)
{
    sr_scene s = scene_of(32, 24, SR_OUTPUT_STATUS);
    s.camera.samples = 4;
    uint8_t *px = render(&s, 2, NULL);
    sr_scene one = s;
    one.camera.samples = 1;
    one.camera.width = 128; /* the same samples, one per pixel */
    one.camera.height = 96;
    uint8_t *fine = render(&one, 2, NULL);
    uint8_t cap[3];
    sr_status_colour(SR_REASON_PHOTON_SPHERE, cap);
    int mixed = 0;
    for (int j = 0; px && fine && j < 12; j++)
        for (int i = 0; i < 32; i++) {
            int any_captured = 0;
            for (int a = 0; a < 4; a++)
                for (int b = 0; b < 4; b++)
                    any_captured |= memcmp(at(fine, &one, 4 * i + b, 4 * j + a), cap, 3) == 0;
            if (any_captured) {
                CHECK(memcmp(at(px, &s, i, j), cap, 3) == 0);
                mixed++;
            }
        }
    CHECK(mixed > 0);
    free(px);
    free(fine);
}

TEST(diagnostic_renders_are_the_same_bytes_on_1_and_4_threads)
{
    for (int k = 0; k < 4; k++) {
        sr_scene s = scene_of(40, 30, DIAGS[k]);
        s.camera.samples = 2;
        s.integrator.method = sr_method_find("rk4");
        s.integrator.step = SR_STEP_FIXED;
        s.integrator.tau = 0.4;
        uint8_t *a = render(&s, 1, NULL), *b = render(&s, 4, NULL);
        CHECK(a && b && memcmp(a, b, (size_t)40 * 30 * 3) == 0);
        free(a);
        free(b);
    }
}

/* The legend bar: bottom left after its title, every band of the scale left to right. */
TEST(the_scale_legend_shows_every_band_in_order)
{
    sr_scene s = scene_of(300, 72, SR_OUTPUT_HAMILTONIAN);
    s.rg = 0;
    uint8_t *px = render(&s, 2, NULL);
    scale sc = scale_for(SR_OUTPUT_HAMILTONIAN);
    int last = -1, seen = 0, y = 72 - 3;     /* the cells' bottom row, below the digits (s = 1) */
    CHECK(px && is_black(at(px, &s, 1, y))); /* the strip's left edge */
    const int x0 = 2 + 4 * (int)strlen(sr_output_legend(SR_OUTPUT_HAMILTONIAN)) + 2; /* after the title */
    for (int i = x0; px && i < 300 && !is_black(at(px, &s, i, y)); i++) {
        int k = decode(at(px, &s, i, y), &sc);
        CHECK(k == last || k == last + 1);
        if (k != last)
            seen++;
        last = k;
    }
    CHECK(seen == sc.n);
    free(px);
}

/* The title's columns [x, x + 4 len - 1) of the strip's text rows (s = 1,
 * the strip's cells from y0): how many of its pixels are ink (not the strip). */
static int ink_in(const uint8_t *px, const sr_scene *s, int x, int len, int y0, const uint8_t strip[3])
{
    int ink = 0;
    for (int j = y0 + 2; j < y0 + 7; j++)
        for (int i = x; i < x + 4 * len - 1; i++)
            ink += memcmp(at(px, s, i, j), strip, 3) != 0;
    return ink;
}

/* Each legend begins with what it shows and in what scale, in words
 * (sr_output_legend: "log10 |H|", "log10 steps", ...), written on its strip
 * before its cells; the cells begin after the words. */
TEST(each_legend_begins_with_what_it_shows_in_words)
{
    const uint8_t black[3] = {0, 0, 0};
    for (int d = 0; d < 3; d++) { /* the log scales */
        sr_scene s = scene_of(400, 72, DIAGS[d]);
        s.rg = 0;
        uint8_t *px = render(&s, 2, NULL);
        const char *words = sr_output_legend(DIAGS[d]);
        CHECK(px && words && strstr(words, "log10") == words);
        if (!px || !words)
            continue;
        const int len = (int)strlen(words), y0 = 72 - 11, x0 = 2 + 4 * len + 2;
        const int ink = ink_in(px, &s, 3, len, y0, black);
        CHECK(ink > 5 * len); /* every capital has several pixels of ink */
        for (int i = 3; i < x0; i++)
            CHECK(is_black(at(px, &s, i, y0 + 8))); /* below the words: the strip, not a cell */
        CHECK(!is_black(at(px, &s, x0, y0 + 8)));  /* the first cell */
        free(px);
    }
    CHECK(sr_output_legend(SR_OUTPUT_IMAGE) == NULL);
}

/* The status legend names its colours: after its title, a swatch per
 * reason present, each as wide as the reason's name written on it. */
TEST(the_status_legend_names_its_colours)
{
    const uint8_t grey[3] = {160, 160, 160};
    sr_scene s = scene_of(480, 72, SR_OUTPUT_STATUS);
    sr_render_stats st;
    uint8_t *px = render(&s, 2, &st);
    CHECK(px != NULL);
    if (!px)
        return;
    const int y0 = 72 - 11, title = 4 * (int)strlen(sr_output_legend(SR_OUTPUT_STATUS)) + 2;
    CHECK(ink_in(px, &s, 3, (int)strlen(sr_output_legend(SR_OUTPUT_STATUS)), y0, grey) > 20);
    int x = 2 + title, names = 0;
    for (int k = 0; k < 64; k++) {
        if (!(st.reasons >> k & 1))
            continue;
        const int w = 4 * (int)strlen(sr_ray_reason_name((sr_ray_reason)k)) + 3;
        uint8_t c[3];
        sr_status_colour((sr_ray_reason)k, c);
        CHECK(memcmp(at(px, &s, x, y0 + 8), c, 3) == 0 && memcmp(at(px, &s, x + w - 1, y0 + 8), c, 3) == 0);
        CHECK(memcmp(at(px, &s, x + w, y0 + 8), c, 3) != 0); /* the gap after it */
        x += w + 1;
        names++;
    }
    CHECK(names >= 2);
    free(px);
}

int main(void)
{
    RUN(each_diagnostic_output_is_a_scene_field_and_renders_direct_saying_why);
    RUN(the_steps_map_is_the_floor_colour_without_a_hole);
    RUN(the_steps_map_grows_toward_the_shadow_edge);
    RUN(the_hamiltonian_map_is_brighter_for_a_coarse_tau);
    RUN(the_error_map_bands_agree_with_exact_on_sample_pixels);
    RUN(the_error_map_shows_the_worst_sample_of_a_pixel);
    RUN(the_status_map_colours_captured_and_failed_rays);
    RUN(the_status_map_shows_the_worst_sample_of_a_pixel);
    RUN(diagnostic_renders_are_the_same_bytes_on_1_and_4_threads);
    RUN(the_scale_legend_shows_every_band_in_order);
    RUN(each_legend_begins_with_what_it_shows_in_words);
    RUN(the_status_legend_names_its_colours);
    return CHECK_EXIT();
}
