/* test_disk_rays.c — a disk scene's rays and pictures: the crossings the
 * tracer finds (and the radii and shifts they give) against the exact ones
 * (sr_exact_crossings: the orbit's closed form), for eyes from 2 to 1000 rg
 * and inclinations from face-on to 89 degrees; then the issue's picture
 * (an eye at 30 rg, 80 degrees): the approaching side brighter and bluer,
 * the far side lifted above the shadow, an order-1 ring just outside it. */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "symray.h"

static const double PI = 3.14159265358979323846;

/* The accuracy bar's shape (docs/physics.md): errors in units of max(1, 1e-5 / |delta|). */
static double bar_unit(double delta)
{
    double w = 1e-5 / fabs(delta);
    return w > 1 ? w : 1;
}

static void disk_scene(sr_scene *s, double r0, double theta_deg, double fov_deg, int w, int h)
{
    sr_scene_defaults(s);
    s->disk.kind = SR_DISK_THIN;
    s->observer.r = r0;
    s->observer.theta = theta_deg;
    s->camera.fov = fov_deg;
    s->camera.width = w;
    s->camera.height = h;
    s->mode = SR_MODE_DIRECT;
    sr_scene_sync_follows(s);
}

/* The in-plane angle of a ray's first crossing of z = 0 (the tracer's rule). */
static double first_psi(const double e1[3], const double e2[3])
{
    double a = atan2(-e1[2], e2[2]);
    while (a <= 0)
        a += PI;
    while (a > PI)
        a -= PI;
    return a;
}

typedef struct {
    long rays, crossings, fates_checked, traced;
    double worst_r, worst_g; /* in the bar's unit, relative */
    long fate_mismatch, count_mismatch;
} tally;

/* Every n x n-th pixel of the scene answered as its mode does (direct:
 * traced; table: looked up in the observer's table, traced only where the
 * table says it cannot answer) and compared with exact. */
static void compare_with_exact(const sr_scene *s, int n, tally *t)
{
    sr_table *table = NULL;
    if (s->mode == SR_MODE_TABLE) {
        sr_table_spec spec;
        sr_table_spec_from_scene(s, &spec);
        CHECK(sr_table_build(&spec, 2, &table, NULL) == SR_OK);
    }
    sr_camera cam;
    CHECK(sr_camera_from_scene(s, &cam, NULL) == SR_OK);
    sr_ray_setup su;
    sr_ray_setup_from_scene(s, &cam, &su);
    const double r0 = s->observer.r, rg = s->rg;
    double e1[3];
    for (int k = 0; k < 3; k++)
        e1[k] = cam.position[k] / r0;
    for (int a = 0; a < n; a++)
        for (int b = 0; b < n; b++) {
            double d[3];
            sr_camera_direction(&cam, (b + 0.5) * cam.width / n, (a + 0.5) * cam.height / n, d);
            memcpy(su.direction, d, sizeof d);
            sr_ray_result res;
            if (!table || sr_table_ray(table, su.position, su.direction, &res) != 0) {
                CHECK(sr_trace_ray(&s->integrator, &su, &res, NULL, NULL, NULL) == SR_OK);
                t->traced += table != NULL;
            }
            t->rays++;
            if (fabs(res.delta) < 1e-6 || res.status == SR_RAY_UNDECIDED)
                continue; /* the knife edge */
            double nr = d[0] * e1[0] + d[1] * e1[1] + d[2] * e1[2], e2[3], np = 0;
            for (int k = 0; k < 3; k++)
                e2[k] = d[k] - nr * e1[k], np += e2[k] * e2[k];
            np = sqrt(np);
            for (int k = 0; k < 3; k++)
                e2[k] /= np;
            double psi[SR_MAX_CROSSINGS], rr[SR_MAX_CROSSINGS];
            int m = sr_exact_crossings(rg, r0, s->sky.radius, r0 * np / sqrt(1 - rg / r0), nr >= 0,
                                       first_psi(e1, e2), SR_MAX_CROSSINGS, psi, rr);
            if (m < 0)
                continue;
            /* Beyond the disk's rim, outward bound, a ray at infinity is in its
             * weak-field tail: the tracer stops recording there, exact does not. */
            int shared = m < res.n_crossings ? m : res.n_crossings;
            for (int k = shared; k < m; k++)
                if (!(rr[k] > s->disk.outer)) {
                    t->count_mismatch++;
                    fprintf(stderr, "  exact only: psi %.17g r %.17g (delta %.3g status %d swept %.17g r_min %g)\n", psi[k], rr[k], res.delta, res.status, res.swept, res.r_min);
                }
            for (int k = shared; k < res.n_crossings; k++)
                if (!(res.crossing[k].r > s->disk.outer) && !isnan(res.crossing[k].r)) { /* NaN: the table knows no radius, far from the disk */
                    t->count_mismatch++;
                    fprintf(stderr, "  traced only: psi %.17g r %.17g (delta %.3g status %d swept %.17g)\n", res.crossing[k].psi, res.crossing[k].r, res.delta, res.status, res.swept);
                }
            m = shared;
            sr_disk_report rep;
            sr_disk_report_ray(s, e1, d, &res, 1.0, &rep);
            const double unit = bar_unit(res.delta);
            for (int k = 0; k < m; k++) {
                if (isnan(res.crossing[k].r)) { /* the table keeps no radius here: it must be far from the annulus */
                    if (rr[k] > s->disk.inner / 1.2 && rr[k] < s->disk.outer * 1.2)
                        t->fate_mismatch++;
                    CHECK_NEAR(res.crossing[k].psi, psi[k], 1e-9);
                    continue;
                }
                t->crossings++;
                /* the bar is on the disk's hits: radii near the annulus (far out, a
                 * table's radius only needs to say it is far) */
                int near_disk = rr[k] > s->disk.inner / 2 && rr[k] < s->disk.outer * 2;
                double rel = near_disk || !table ? fabs(res.crossing[k].r - rr[k]) / rr[k] / unit : 0;
                if (rel > t->worst_r) {
                    t->worst_r = rel;
                    if (getenv("DISK_DEBUG") && rel > 1e-7)
                        fprintf(stderr, "    worst: psi %.6f r %.10f exact %.10f delta %.3g b %.6f status %d\n", psi[k], res.crossing[k].r, rr[k], res.delta, res.b, res.status);
                }
                CHECK_NEAR(res.crossing[k].psi, psi[k], 1e-9);
                /* the fate (inside the annulus or not), away from the edges */
                const double edge = 1e-6 * unit;
                int near_edge = fabs(rr[k] / s->disk.inner - 1) < edge || fabs(rr[k] / s->disk.outer - 1) < edge;
                int inside = rr[k] >= s->disk.inner && rr[k] <= s->disk.outer;
                if (!near_edge) {
                    t->fates_checked++;
                    if (inside != rep.crossing[k].inside)
                        t->fate_mismatch++;
                }
                if (inside && rep.crossing[k].inside) {
                    double lz = -res.b * (e1[0] * e2[1] - e1[1] * e2[0]);
                    double g = sr_disk_redshift(rg, rr[k], r0, lz);
                    double relg = fabs(rep.crossing[k].g - g) / g / unit;
                    if (relg > t->worst_g)
                        t->worst_g = relg;
                }
            }
        }
    sr_table_free(table);
}

/* The issue's bar: radii and shifts within 1e-7 (relative, in the bar's
 * unit), every fate away from the edges right, no crossing missed. */
static void meets_the_bar(const tally *t)
{
    CHECK(t->crossings > 0);
    CHECK(t->worst_r <= 1e-7);
    CHECK(t->worst_g <= 1e-7);
    CHECK(t->fate_mismatch == 0);
    CHECK(t->count_mismatch == 0);
}

TEST(direct_crossings_meet_the_bar_against_exact_for_eyes_from_2_to_1000_rg_and_every_inclination)
{
    const double eyes[][2] = {{2, 120}, {6, 110}, {20, 70}, {1000, 2.2}}; /* r0, fov covering the disk */
    const double inclinations[] = {0, 30, 60, 80, 89};
    for (size_t e = 0; e < sizeof eyes / sizeof eyes[0]; e++)
        for (size_t i = 0; i < sizeof inclinations / sizeof inclinations[0]; i++) {
            sr_scene s;
            disk_scene(&s, eyes[e][0], inclinations[i], eyes[e][1], 64, 64);
            tally t = {0};
            compare_with_exact(&s, 24, &t);
            printf("  r0 %6g theta %2g: %ld rays, %ld crossings, worst r %.2g g %.2g (bar units), "
                   "%ld count and %ld fate mismatches of %ld\n",
                   eyes[e][0], inclinations[i], t.rays, t.crossings, t.worst_r, t.worst_g, t.count_mismatch,
                   t.fate_mismatch, t.fates_checked);
            meets_the_bar(&t);
        }
}

TEST(the_global_frame_finds_the_same_crossings_by_the_sign_of_z)
{
    const double inclinations[] = {30, 60, 80, 89};
    for (size_t i = 0; i < sizeof inclinations / sizeof inclinations[0]; i++) {
        sr_scene s;
        disk_scene(&s, 20, inclinations[i], 70, 64, 64);
        s.integrator.frame = SR_FRAME_GLOBAL;
        s.integrator.method = sr_method_find("dopri5");
        tally t = {0};
        compare_with_exact(&s, 16, &t);
        printf("  global, theta %2g: %ld crossings, worst r %.2g g %.2g (bar units)\n", inclinations[i], t.crossings,
               t.worst_r, t.worst_g);
        meets_the_bar(&t);
    }
}

/* ---------------------------------------------------------------- the picture
 * The issue's scene: an eye at 30 rg, 80 degrees from the disk's axis, fov
 * 70 degrees, looking at the hole (the image's right is +y, so the disk's
 * prograde matter comes toward the eye on the left). */
#define PW 192
#define PH 108

static void issue_scene(sr_scene *s)
{
    disk_scene(s, 30, 80, 70, PW, PH);
}

/* The ray through (x, y) of the scene's camera and the disk's view of it. */
static void trace_at(const sr_scene *s, const sr_camera *cam, double x, double y, sr_ray_result *res,
                     sr_disk_report *rep)
{
    sr_ray_setup su;
    sr_ray_setup_from_scene(s, cam, &su);
    sr_camera_direction(cam, x, y, su.direction);
    CHECK(sr_trace_ray(&s->integrator, &su, res, NULL, NULL, NULL) == SR_OK);
    double e1[3], d[3], dn = sqrt(su.direction[0] * su.direction[0] + su.direction[1] * su.direction[1] +
                                  su.direction[2] * su.direction[2]);
    for (int k = 0; k < 3; k++) {
        e1[k] = cam->position[k] / s->observer.r;
        d[k] = su.direction[k] / dn;
    }
    sr_disk_report_ray(s, e1, d, res, 1.0, rep);
}

static double luma(const uint8_t *p) { return 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2]; }

TEST(the_approaching_left_side_is_brighter_and_bluer_than_the_receding_right)
{
    sr_scene s;
    issue_scene(&s);
    s.camera.exposure = -2; /* below saturation, so brightness can differ */
    sr_camera cam;
    CHECK(sr_camera_from_scene(&s, &cam, NULL) == SR_OK);
    uint8_t *img = malloc(3 * PW * PH);
    sr_render_control ctl = {.threads = 2};
    sr_sky *sky = sr_sky_new_stars();
    CHECK(sr_render(&s, sky, img, &ctl, NULL, NULL) == SR_OK);
    long pairs = 0, brighter = 0, bluer = 0;
    double g_ratio_min = INFINITY;
    for (int j = 0; j < PH; j += 3)
        for (int i = 0; i < PW / 2; i += 3) {
            sr_ray_result a, b;
            sr_disk_report ra, rb;
            trace_at(&s, &cam, i + 0.5, j + 0.5, &a, &ra);
            trace_at(&s, &cam, PW - i - 0.5, j + 0.5, &b, &rb);
            if (ra.hit < 0 || rb.hit < 0)
                continue;
            const sr_disk_crossing *ha = &ra.crossing[ra.hit], *hb = &rb.crossing[rb.hit];
            CHECK_NEAR(ha->r, hb->r, 1e-6 * ha->r); /* mirror images of one another */
            if (fabs(ha->g / hb->g - 1) < 1e-3)
                continue; /* on the line of sight: no Doppler either way */
            pairs++;
            CHECK(ha->g > hb->g); /* the left is blueshifted against the right */
            g_ratio_min = fmin(g_ratio_min, ha->g / hb->g);
            const uint8_t *pa = img + 3 * ((size_t)j * PW + i), *pb = img + 3 * ((size_t)j * PW + (PW - 1 - i));
            brighter += luma(pa) > luma(pb);
            bluer += (pa[2] + 1.0) / (pa[0] + 1.0) > (pb[2] + 1.0) / (pb[0] + 1.0);
        }
    printf("  %ld mirrored disk pairs: %ld brighter and %ld bluer on the left; g left/right >= %.3f\n", pairs,
           brighter, bluer, g_ratio_min);
    CHECK(pairs > 100);
    CHECK(brighter >= pairs * 95 / 100);
    CHECK(bluer >= pairs * 95 / 100);
    sr_sky_free(sky);
    free(img);
}

/* The shadow's top along the image's centre column: the first row (going
 * up from the centre, in steps of a tenth of a pixel) whose ray is not captured. */
static double shadow_top(const sr_scene *s, const sr_camera *cam)
{
    for (double y = PH / 2.0; y > 0; y -= 0.1) {
        sr_ray_result res;
        sr_disk_report rep;
        trace_at(s, cam, PW / 2.0, y, &res, &rep);
        if (res.status != SR_RAY_CAPTURED)
            return y;
    }
    return 0;
}

TEST(the_far_side_of_the_disk_shows_above_the_shadow)
{
    sr_scene s;
    issue_scene(&s);
    sr_camera cam;
    CHECK(sr_camera_from_scene(&s, &cam, NULL) == SR_OK);
    double top = shadow_top(&s, &cam);
    CHECK(top > 1 && top < PH / 2.0);
    /* above the shadow and its thin rings: order-0 light from behind the hole */
    int far_side = 0;
    for (double y = top - 1; y > top - 15 && y > 0; y -= 1) {
        sr_ray_result res;
        sr_disk_report rep;
        trace_at(&s, &cam, PW / 2.0, y, &res, &rep);
        if (rep.hit < 0)
            continue;
        const sr_disk_crossing *h = &rep.crossing[rep.hit];
        /* the eye sits at phi = 0: the far side is phi = 180 degrees */
        double d[3];
        sr_camera_direction(&cam, PW / 2.0, y, d);
        double dn = sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]), e1[3];
        for (int k = 0; k < 3; k++)
            d[k] /= dn, e1[k] = cam.position[k] / s.observer.r;
        if (h->order == 0 && fabs(sr_disk_crossing_phi(e1, d, h->psi) - PI) < 0.1)
            far_side++;
    }
    printf("  shadow top at y = %.1f; %d of the 14 pixels above it show the far side\n", top, far_side);
    CHECK(far_side >= 5);
}

/* Below the hole the disk's near side lies in front of the shadow's edge
 * (an opaque disk hides what is behind it), so the ring shows wherever the
 * near side does not cover the edge: all of the upper half. */
TEST(an_order_1_ring_of_disk_light_lies_just_outside_the_shadow_where_the_near_side_leaves_it_open)
{
    sr_scene s;
    issue_scene(&s);
    sr_camera cam;
    CHECK(sr_camera_from_scene(&s, &cam, NULL) == SR_OK);
    const double bc = SR_CRITICAL_B * s.rg;
    int angles = 16, seen = 0, covered = 0;
    for (int a = 0; a < angles; a++) {
        double pa = 2 * PI * a / angles, cx = PW / 2.0, cy = PH / 2.0;
        int ring = 0, near_side = 0;
        /* outward from the centre in steps of 1/100 pixel, until a ray 10% beyond b_c */
        for (double rho = 0; rho < PW && !ring; rho += 0.01) {
            sr_ray_result res;
            sr_disk_report rep;
            trace_at(&s, &cam, cx + rho * cos(pa), cy + rho * sin(pa), &res, &rep);
            if (res.status == SR_RAY_CAPTURED || res.status == SR_RAY_UNDECIDED || res.delta < 1e-6)
                continue;
            if (res.b > 1.1 * bc)
                break;
            if (rep.hit >= 0 && rep.crossing[rep.hit].order == 1)
                ring = 1;
            if (rep.hit >= 0 && rep.crossing[rep.hit].order == 0 && rep.crossing[rep.hit].psi < PI / 2)
                near_side = 1;
        }
        seen += ring;
        covered += !ring && near_side;
    }
    printf("  an order-1 disk image within 10%% of b_c at %d of %d position angles, the near side in front at %d\n",
           seen, angles, covered);
    CHECK(seen + covered == angles);
    CHECK(seen >= angles / 2);
}

TEST(table_crossings_meet_the_bar_against_exact_for_eyes_from_2_to_1000_rg_and_every_inclination)
{
    const double eyes[][2] = {{2, 120}, {6, 110}, {20, 70}, {1000, 2.2}};
    const double inclinations[] = {0, 30, 60, 80, 89};
    for (size_t e = 0; e < sizeof eyes / sizeof eyes[0]; e++)
        for (size_t i = 0; i < sizeof inclinations / sizeof inclinations[0]; i++) {
            sr_scene s;
            disk_scene(&s, eyes[e][0], inclinations[i], eyes[e][1], 64, 64);
            s.mode = SR_MODE_TABLE;
            tally t = {0};
            compare_with_exact(&s, 40, &t);
            printf("  table, r0 %6g theta %2g: %ld rays (%ld traced), %ld crossings, worst r %.2g g %.2g (bar units), "
                   "%ld count and %ld fate mismatches of %ld\n",
                   eyes[e][0], inclinations[i], t.rays, t.traced, t.crossings, t.worst_r, t.worst_g, t.count_mismatch,
                   t.fate_mismatch, t.fates_checked);
            meets_the_bar(&t);
        }
}

int main(void)
{
    RUN(direct_crossings_meet_the_bar_against_exact_for_eyes_from_2_to_1000_rg_and_every_inclination);
    RUN(the_global_frame_finds_the_same_crossings_by_the_sign_of_z);
    RUN(table_crossings_meet_the_bar_against_exact_for_eyes_from_2_to_1000_rg_and_every_inclination);
    RUN(the_approaching_left_side_is_brighter_and_bluer_than_the_receding_right);
    RUN(the_far_side_of_the_disk_shows_above_the_shadow);
    RUN(an_order_1_ring_of_disk_light_lies_just_outside_the_shadow_where_the_near_side_leaves_it_open);
    return CHECK_EXIT();
}
