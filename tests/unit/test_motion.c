/* test_motion.c — the moving eye: aberration and Doppler against identities
 * (v = 0 is the identity, a boost and its inverse compose to the identity),
 * the eye's tetrad (mode direct's route) against the aberration formula
 * (mode table's), each motion's 4-velocity against its stated speed, the
 * rules that name observer.motion and observer.velocity, and whole frames:
 * mode table against mode direct, and each against `exact`, for orbiting,
 * falling and given-velocity eyes; the uniform sky against its closed form,
 * and a moving eye's disk g against p.u. */
#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "rays.h"
#include "symray.h"

static double norm3(const double a[3]) { return sqrt(a[0] * a[0] + a[1] * a[1] + a[2] * a[2]); }

/* A fixed spread of unit directions: a Fibonacci sphere of n points. */
static void sphere_point(int k, int n, double d[3])
{
    double z = 1.0 - (2.0 * k + 1.0) / n, rho = sqrt(1.0 - z * z), a = 2.399963229728653 * k;
    d[0] = rho * cos(a);
    d[1] = rho * sin(a);
    d[2] = z;
}

TEST(zero_velocity_is_the_identity)
{
    const double v[3] = {0, 0, 0};
    for (int k = 0; k < 200; k++) {
        double d[3], out[3];
        sphere_point(k, 200, d);
        CHECK(sr_aberrate(v, d, out) == 1.0);
        CHECK(out[0] == d[0] && out[1] == d[1] && out[2] == d[2]);
        CHECK(sr_doppler_static(v, d) == 1.0);
    }
    /* and the static eye's tetrad is the static frame */
    sr_scene s;
    sr_scene_defaults(&s);
    s.observer.theta = 63;
    s.observer.phi = 141;
    sr_observer_frame fr;
    sr_observer_frame_from_scene(&s, &fr);
    double worst = 0;
    for (int k = 0; k < 200; k++) {
        double d[3], out[3];
        sphere_point(k, 200, d);
        CHECK_NEAR(sr_observer_frame_direction(&fr, d, out), 1.0, 1e-15);
        worst = fmax(worst, angle_between(d, out));
    }
    CHECK(worst < 1e-15);
}

TEST(a_boost_and_its_inverse_compose_to_the_identity)
{
    const double vs[][3] = {{0.3, 0, 0}, {0, -0.7, 0.1}, {0.5, 0.5, -0.5}, {0.99, 0, 0}, {-0.2, 0.9, 0.3}};
    double worst = 0, worst_d = 0;
    for (size_t q = 0; q < sizeof vs / sizeof vs[0]; q++) {
        const double *v = vs[q], minus[3] = {-v[0], -v[1], -v[2]};
        for (int k = 0; k < 500; k++) {
            double d[3], there[3], back[3];
            sphere_point(k, 500, d);
            double D = sr_aberrate(v, d, there), Dback = sr_aberrate(minus, there, back);
            CHECK_NEAR(norm3(there), 1.0, 1e-14);
            worst = fmax(worst, angle_between(d, back));
            worst_d = fmax(worst_d, fabs(D * Dback - 1.0));
            /* D from either side of the boost: 1/(gamma (1 - v.d')) = gamma (1 + v.d) */
            CHECK_NEAR(sr_doppler_static(v, there) / D, 1.0, 1e-13);
        }
    }
    printf("  boost then inverse: worst angle %.3g rad, worst |D D' - 1| %.3g\n", worst, worst_d);
    CHECK(worst < 1e-13);
    CHECK(worst_d < 1e-13);
}

/* Light from straight ahead of an eye moving at v is blueshifted by
 * sqrt((1 + v)/(1 - v)) and stays ahead; from straight behind, redshifted. */
TEST(light_from_ahead_is_blueshifted_by_the_relativistic_doppler_factor)
{
    const double v[3] = {0, 0.6, 0}, ahead[3] = {0, 1, 0}, behind[3] = {0, -1, 0};
    double out[3];
    CHECK_NEAR(sr_aberrate(v, ahead, out), 2.0, 1e-15); /* sqrt(1.6 / 0.4) */
    CHECK_NEAR(out[1], 1.0, 1e-15);
    CHECK_NEAR(sr_aberrate(v, behind, out), 0.5, 1e-15);
    CHECK_NEAR(out[1], -1.0, 1e-15);
    /* light the eye sees at 90 degrees came from behind in the static frame: cos = -v */
    const double side[3] = {1, 0, 0};
    CHECK_NEAR(sr_aberrate(v, side, out), 1.0 / 1.25, 1e-15);
    CHECK_NEAR(out[1], -0.6, 1e-15);
}

static sr_scene eye(sr_motion m, double r, double theta)
{
    sr_scene s;
    sr_scene_defaults(&s);
    s.observer.motion = m;
    s.observer.r = r;
    s.observer.theta = theta;
    s.observer.phi = 30;
    return s;
}

/* Each motion's 4-velocity (from its geodesic's constants) against the speed
 * the static observer measures (the stated formula): u = gamma (n + v e). */
TEST(each_motion_s_four_velocity_moves_at_its_stated_speed)
{
    sr_scene eyes[3] = {eye(SR_MOTION_ORBIT, 6, 90), eye(SR_MOTION_ORBIT, 1.7, 40), eye(SR_MOTION_INFALL, 1.3, 120)};
    for (int q = 0; q < 3; q++) {
        sr_observer_frame fr;
        sr_observer_frame_from_scene(&eyes[q], &fr);
        double v[3];
        sr_observer_velocity(&eyes[q], v);
        const double gamma = 1.0 / sqrt(1.0 - v[0] * v[0] - v[1] * v[1] - v[2] * v[2]);
        /* gamma = -u.n = f u^t n^t */
        CHECK_NEAR(fr.f * fr.u[0] * fr.n[0], gamma, 1e-13 * gamma);
        /* the spatial part: u^r / sqrt f, u^th, u^ph = gamma (v.er, v.eth, v.eph) */
        CHECK_NEAR(fr.u[1] / sqrt(fr.f), gamma * (v[0] * fr.er[0] + v[1] * fr.er[1] + v[2] * fr.er[2]), 1e-13 * gamma);
        CHECK_NEAR(fr.u[3], gamma * (v[0] * fr.eph[0] + v[1] * fr.eph[1] + v[2] * fr.eph[2]), 1e-13 * gamma);
        CHECK_NEAR(fr.u[2], 0, 1e-15);
    }
}

/* Mode direct's route (the photon's 4-momentum from the eye's tetrad,
 * projected on the static observer) and mode table's (the aberration
 * formula) give one direction and one D. */
TEST(the_eye_s_tetrad_and_the_aberration_formula_agree)
{
    sr_scene eyes[4] = {eye(SR_MOTION_ORBIT, 6, 90), eye(SR_MOTION_ORBIT, 1.6, 20), eye(SR_MOTION_INFALL, 1.05, 75),
                        eye(SR_MOTION_VELOCITY, 3, 0)};
    eyes[3].observer.velocity_set = 1;
    eyes[3].observer.velocity[0] = -0.4;
    eyes[3].observer.velocity[1] = 0.75;
    eyes[3].observer.velocity[2] = 0.3;
    double worst = 0, worst_d = 0;
    for (int q = 0; q < 4; q++) {
        CHECK(sr_scene_validate(&eyes[q], NULL) == SR_OK);
        sr_observer_frame fr;
        sr_observer_frame_from_scene(&eyes[q], &fr);
        double v[3];
        sr_observer_velocity(&eyes[q], v);
        for (int k = 0; k < 400; k++) {
            double d[3], a[3], b[3];
            sphere_point(k, 400, d);
            double Da = sr_aberrate(v, d, a), Db = sr_observer_frame_direction(&fr, d, b);
            worst = fmax(worst, angle_between(a, b));
            worst_d = fmax(worst_d, fabs(Db / Da - 1.0));
        }
    }
    printf("  tetrad vs formula: worst angle %.3g rad, worst |D/D - 1| %.3g\n", worst, worst_d);
    CHECK(worst < 1e-13);
    CHECK(worst_d < 1e-13);
}

static int fails_on(sr_scene s, const char *field)
{
    sr_error err;
    memset(&err, 0, sizeof err);
    int bad = sr_scene_validate(&s, &err) != SR_OK;
    if (bad && strcmp(err.field, field) != 0)
        fprintf(stderr, "  named %s, wanted %s: %s\n", err.field, field, err.message);
    return bad && strcmp(err.field, field) == 0 && err.kind == SR_ERR_RULE;
}

TEST(bad_motions_are_refused_naming_the_field)
{
    CHECK(fails_on(eye(SR_MOTION_ORBIT, 1.5, 90), "observer.motion"));  /* at the photon sphere */
    CHECK(fails_on(eye(SR_MOTION_ORBIT, 1.2, 90), "observer.motion"));  /* inside it */
    CHECK(fails_on(eye(SR_MOTION_ORBIT, 10, 0), "observer.motion"));    /* at a pole */
    CHECK(fails_on(eye(SR_MOTION_ORBIT, 10, 180), "observer.motion"));
    CHECK(fails_on(eye(SR_MOTION_VELOCITY, 10, 90), "observer.velocity")); /* missing */
    sr_scene s = eye(SR_MOTION_INFALL, 10, 90);
    s.observer.velocity_set = 1; /* given with another motion */
    CHECK(fails_on(s, "observer.velocity"));
    s.observer.motion = SR_MOTION_VELOCITY;
    s.observer.velocity[0] = 0.6;
    s.observer.velocity[1] = 0.8; /* |v| = 1 */
    CHECK(fails_on(s, "observer.velocity"));
    s.observer.velocity[1] = 0.79;
    CHECK(sr_scene_validate(&s, NULL) == SR_OK);
    sr_scene ok = eye(SR_MOTION_ORBIT, 1.51, 90);
    CHECK(sr_scene_validate(&ok, NULL) == SR_OK);
}

/* ------------------------------------------------------ whole frames */

/* The scene's camera and its eye's local frame. */
static void camera_and_frame(const sr_scene *s, sr_camera *cam, sr_observer_frame *fr)
{
    CHECK(sr_camera_from_scene(s, cam, NULL) == SR_OK);
    sr_observer_frame_from_scene(s, fr);
}

static double bar_unit(double delta)
{
    double w = 1e-5 / fabs(delta);
    return w > 1 ? w : 1;
}

/* Every pixel of s's frame found both ways: mode table's (aberration, then
 * the observer's deflection table) and mode direct's (the tetrad, then the
 * scene's integrator), and each against `exact` from its own static
 * direction. Returns the worst table-vs-direct angle in the bar's unit
 * (1e-8 rad max(1, 1e-5/delta)); fates must agree away from the edge. */
static double table_against_direct(const sr_scene *s, double *vs_exact)
{
    sr_camera cam;
    sr_observer_frame fr;
    camera_and_frame(s, &cam, &fr);
    sr_table_spec spec;
    sr_table_spec_from_scene(s, &spec);
    sr_table *t = NULL;
    CHECK(sr_table_build(&spec, 0, &t, NULL) == SR_OK);
    sr_ray_setup su;
    sr_ray_setup_from_scene(s, &cam, &su);
    double worst = 0;
    *vs_exact = 0;
    long escaped = 0;
    for (int j = 0; j < s->camera.height; j++)
        for (int i = 0; i < s->camera.width; i++) {
            double d_cam[3];
            sr_camera_direction(&cam, i + 0.5, j + 0.5, d_cam);
            sr_ray_setup ta = su, di = su;
            sr_aberrate(cam.velocity, d_cam, ta.direction);
            sr_observer_frame_direction(&fr, d_cam, di.direction);
            sr_ray_result rt, rd;
            CHECK(sr_table_ray(t, ta.position, ta.direction, &rt) == 0);
            CHECK(sr_trace_ray(&s->integrator, &di, &rd, NULL, NULL, NULL) == SR_OK);
            sr_ray_result et = exact_of(&ta), ed = exact_of(&di);
            if (fabs(et.delta) < 1e-9 || et.status == SR_RAY_UNDECIDED)
                continue;
            CHECK(rt.status == rd.status && rt.status == et.status && rd.status == ed.status);
            if (rt.status != SR_RAY_ESCAPED || rd.status != SR_RAY_ESCAPED)
                continue;
            escaped++;
            const double unit = 1e-8 * bar_unit(et.delta);
            worst = fmax(worst, angle_between(rt.sky, rd.sky) / unit);
            *vs_exact = fmax(*vs_exact, fmax(angle_between(rt.sky, et.sky), angle_between(rd.sky, ed.sky)) / unit);
        }
    CHECK(escaped > s->camera.width * s->camera.height / 10);
    sr_table_free(t);
    return worst;
}

TEST(a_moving_eye_in_table_mode_matches_direct_mode_within_the_tracer_s_bar)
{
    sr_scene eyes[5] = {eye(SR_MOTION_ORBIT, 6, 90), eye(SR_MOTION_ORBIT, 4, 60), eye(SR_MOTION_INFALL, 4, 90),
                        eye(SR_MOTION_INFALL, 3, 90), eye(SR_MOTION_VELOCITY, 10, 70)};
    const char *names[5] = {"orbit 6 rg", "orbit 4 rg, theta 60", "infall 4 rg", "infall 3 rg, looking back",
                            "velocity 10 rg"};
    /* falling, looking back up the way it came */
    eyes[3].camera.forward_set = 1;
    double th = 90 * M_PI / 180, ph = 30 * M_PI / 180;
    eyes[3].camera.forward[0] = sin(th) * cos(ph);
    eyes[3].camera.forward[1] = sin(th) * sin(ph);
    eyes[3].camera.forward[2] = cos(th);
    eyes[4].observer.velocity_set = 1;
    eyes[4].observer.velocity[0] = 0.3;
    eyes[4].observer.velocity[1] = -0.5;
    eyes[4].observer.velocity[2] = 0.2;
    for (int q = 0; q < 5; q++) {
        eyes[q].camera.width = 40;
        eyes[q].camera.height = 24;
        eyes[q].camera.fov = 100;
        double vs_exact;
        double worst = table_against_direct(&eyes[q], &vs_exact);
        printf("  %-26s table vs direct %.3g bar, worst against exact %.3g bar\n", names[q], worst, vs_exact);
        CHECK(worst <= 1.0);
        CHECK(vs_exact <= 1.0);
    }
}

/* ------------------------------------------------------ the uniform sky */

/* The test's own light, not the renderer's tables: the blackbody's XYZ by
 * the CIE integration itself (sr_blackbody_xyz, no 4096-entry table, no
 * interpolation), to linear sRGB, the exposure, 1 - e^-x and the sRGB
 * transfer by pow, rounded to a byte. */
static void expected_bytes(double T, double T_ref, double exposure, uint8_t out[3])
{
    double xyz[3], ref[3], rgb[3];
    sr_blackbody_xyz(T, xyz);
    sr_blackbody_xyz(T_ref, ref);
    sr_xyz_to_linear_srgb(xyz, rgb);
    for (int k = 0; k < 3; k++) {
        double lin = rgb[k] / ref[1] * exp2(exposure);
        double c = lin > 0 ? 1.0 - exp(-lin) : 0.0;
        double v = c <= 0.0031308 ? 12.92 * c : 1.055 * pow(c, 1.0 / 2.4) - 0.055;
        out[k] = (uint8_t)lround(fmin(fmax(v, 0.0), 1.0) * 255.0);
    }
}

/* The shift of the light an eye sees along d_cam, from the photon's own
 * 4-momentum: p = (1, -d_cam) on the eye's orthonormal frame (unit energy,
 * -p.u = 1), carried to the static frame by the Lorentz matrix of v
 * (Lambda^0_0 = gamma, Lambda^0_i = Lambda^i_0 = gamma v_i, Lambda^i_j =
 * delta_ij + (gamma - 1) v_i v_j / v^2); the static observer at R measures
 * -p.u_R = p_t / sqrt(1 - rg/R) with p_t = sqrt(f) p^0 conserved. s = 1 / that.
 * d_static: where it comes from, for the ray's fate. */
static double shift_of(const sr_scene *s, const double v[3], const double d_cam[3], double d_static[3])
{
    const double v2 = v[0] * v[0] + v[1] * v[1] + v[2] * v[2], gamma = 1.0 / sqrt(1.0 - v2);
    const double p_eye[4] = {1.0, -d_cam[0], -d_cam[1], -d_cam[2]};
    double L[4][4] = {{gamma, gamma * v[0], gamma * v[1], gamma * v[2]}};
    for (int i = 0; i < 3; i++) {
        L[i + 1][0] = gamma * v[i];
        for (int j = 0; j < 3; j++)
            L[i + 1][j + 1] = (i == j) + (v2 > 0 ? (gamma - 1.0) * v[i] * v[j] / v2 : 0.0);
    }
    double p[4] = {0, 0, 0, 0};
    for (int a = 0; a < 4; a++)
        for (int b = 0; b < 4; b++)
            p[a] += L[a][b] * p_eye[b];
    for (int k = 0; k < 3; k++)
        d_static[k] = -p[k + 1] / p[0];
    const double pt = sqrt(1.0 - s->rg / s->observer.r) * p[0];
    const double at_R = isinf(s->sky.radius) ? 1.0 : sqrt(1.0 - s->rg / s->sky.radius);
    return at_R / pt;
}

/* Renders s (samples 1) and checks every pixel against its closed form:
 * the shadow black, every escaped pixel the blackbody at s T. Returns the
 * worst byte difference; *distinct: how many different sky colours. */
static int uniform_sky_against_closed_form(const sr_scene *s, int *distinct)
{
    const int W = s->camera.width, H = s->camera.height;
    uint8_t *img = malloc((size_t)W * H * 3);
    sr_sky *sky = sr_sky_new_uniform();
    CHECK(img && sky && sr_render(s, sky, img, NULL, NULL, NULL) == SR_OK);
    sr_camera cam;
    CHECK(sr_camera_from_scene(s, &cam, NULL) == SR_OK);
    double v[3];
    sr_observer_velocity(s, v);
    int worst = 0, checked = 0;
    uint8_t seen[64][3];
    *distinct = 0;
    for (int j = 0; j < H; j++)
        for (int i = 0; i < W; i++) {
            double d_cam[3], d[3];
            sr_camera_direction(&cam, i + 0.5, j + 0.5, d_cam);
            const double shift = shift_of(s, v, d_cam, d);
            sr_ray_setup su;
            sr_ray_setup_from_scene(s, &cam, &su);
            memcpy(su.direction, d, sizeof d);
            sr_ray_result ex = exact_of(&su);
            if (fabs(ex.delta) < 1e-6 || ex.status == SR_RAY_UNDECIDED)
                continue; /* at the shadow's edge: the fate is a knife's */
            uint8_t want[3] = {0, 0, 0};
            if (ex.status == SR_RAY_ESCAPED)
                expected_bytes(shift * s->sky.temperature, s->sky.temperature, s->camera.exposure, want);
            const uint8_t *got = img + 3 * ((size_t)j * W + i);
            for (int k = 0; k < 3; k++)
                worst = abs(got[k] - want[k]) > worst ? abs(got[k] - want[k]) : worst;
            checked++;
            if (ex.status == SR_RAY_ESCAPED) {
                int known = 0;
                for (int q = 0; q < *distinct && !known; q++)
                    known = memcmp(seen[q], got, 3) == 0;
                if (!known && *distinct < 64)
                    memcpy(seen[(*distinct)++], got, 3);
            }
        }
    CHECK(checked > W * H / 2);
    free(img);
    sr_sky_free(sky);
    return worst;
}

TEST(the_uniform_sky_matches_its_closed_form_to_8_bit_rounding)
{
    sr_scene eyes[5] = {eye(SR_MOTION_STATIC, 4, 90), eye(SR_MOTION_ORBIT, 6, 90), eye(SR_MOTION_INFALL, 3, 90),
                        eye(SR_MOTION_VELOCITY, 10, 70), eye(SR_MOTION_INFALL, 2, 50)};
    const char *names[5] = {"static 4 rg", "orbit 6 rg", "infall 3 rg", "velocity 10 rg, sky at 40 rg",
                            "infall 2 rg, direct, 9000 K"};
    eyes[3].observer.velocity_set = 1;
    eyes[3].observer.velocity[0] = -0.6;
    eyes[3].observer.velocity[1] = 0.2;
    eyes[3].sky.radius = 40;
    eyes[4].mode = SR_MODE_DIRECT;
    eyes[4].sky.temperature = 9000;
    int overall = 0;
    for (int q = 0; q < 5; q++) {
        sr_scene *s = &eyes[q];
        s->sky.kind = SR_SKY_UNIFORM;
        s->camera.width = 64;
        s->camera.height = 36;
        s->camera.fov = 120;
        s->camera.exposure = -2.5;
        int distinct;
        int worst = uniform_sky_against_closed_form(s, &distinct);
        printf("  %-30s worst byte error %d, %d distinct sky colours\n", names[q], worst, distinct);
        CHECK(worst <= 1);
        overall = worst > overall ? worst : overall;
        if (q == 0) /* a static eye: one colour all around the shadow, no seams */
            CHECK(distinct == 1);
        else /* a moving eye: the D pattern */
            CHECK(distinct > 8);
    }
}

/* ------------------------------------------------------ the disk */

/* A moving eye's disk: g = E_eye / E_gas from the test's own photon (unit
 * energy in the eye's frame, carried to the static frame by its Lorentz
 * matrix; E = sqrt(f) p^0 and L_z = (r_o e1 x p)_z conserved; the gas's
 * -p.u = u^t (E - Omega L_z)) against the render's report (the static g
 * times D) at every disk pixel of the frame, traced directly. */
static double disk_g_against_p_dot_u(const sr_scene *s, long *hits)
{
    sr_camera cam;
    sr_observer_frame fr;
    camera_and_frame(s, &cam, &fr);
    sr_ray_setup su;
    sr_ray_setup_from_scene(s, &cam, &su);
    double v[3], e1[3], worst = 0;
    sr_observer_velocity(s, v);
    for (int k = 0; k < 3; k++)
        e1[k] = cam.position[k] / s->observer.r;
    const double M = 0.5 * s->rg, ro = s->observer.r;
    *hits = 0;
    for (int j = 0; j < s->camera.height; j++)
        for (int i = 0; i < s->camera.width; i++) {
            double d_cam[3], d_test[3];
            sr_camera_direction(&cam, i + 0.5, j + 0.5, d_cam);
            const double D = sr_observer_frame_direction(&fr, d_cam, su.direction);
            sr_ray_result res;
            CHECK(sr_trace_ray(&s->integrator, &su, &res, NULL, NULL, NULL) == SR_OK);
            sr_disk_report rep;
            sr_disk_report_ray(s, e1, su.direction, &res, D, &rep);
            if (rep.hit < 0)
                continue;
            /* the test's photon in the static frame: its energy p^0 there from
             * shift_of (a sky at infinity: shift = 1 / (sqrt f p^0)) */
            const double shift = shift_of(s, v, d_cam, d_test);
            const double p0 = 1.0 / (shift * sqrt(1.0 - s->rg / ro));
            double p[3];
            for (int k = 0; k < 3; k++)
                p[k] = -d_test[k] * p0; /* the photon travels along -d: |p| = p^0 */
            const double E = sqrt(1.0 - s->rg / ro) * p0;
            const double Lz = ro * (e1[0] * p[1] - e1[1] * p[0]);
            const double r = rep.crossing[rep.hit].r, omega = sqrt(M / (r * r * r));
            const double g_want = 1.0 / ((E - omega * Lz) / sqrt(1.0 - 3.0 * M / r));
            worst = fmax(worst, fabs(rep.crossing[rep.hit].g / g_want - 1.0));
            (*hits)++;
        }
    return worst;
}

TEST(a_moving_eye_sees_the_disk_s_g_times_its_doppler_factor)
{
    sr_scene eyes[2] = {eye(SR_MOTION_ORBIT, 30, 80), eye(SR_MOTION_VELOCITY, 25, 70)};
    eyes[1].observer.velocity_set = 1;
    eyes[1].observer.velocity[1] = 0.5;
    eyes[1].observer.velocity[2] = -0.3;
    for (int q = 0; q < 2; q++) {
        sr_scene *s = &eyes[q];
        s->disk.kind = SR_DISK_THIN;
        sr_scene_sync_follows(s);
        s->camera.width = 48;
        s->camera.height = 27;
        s->camera.fov = 70;
        CHECK(sr_scene_validate(s, NULL) == SR_OK);
        long hits;
        const double worst = disk_g_against_p_dot_u(s, &hits);
        printf("  %s: %ld disk pixels, worst |g / g(p.u) - 1| %.3g\n", sr_motion_name(s->observer.motion), hits, worst);
        CHECK(hits > 50);
        CHECK(worst < 1e-9);
    }
}

int main(void)
{
    RUN(zero_velocity_is_the_identity);
    RUN(a_boost_and_its_inverse_compose_to_the_identity);
    RUN(light_from_ahead_is_blueshifted_by_the_relativistic_doppler_factor);
    RUN(each_motion_s_four_velocity_moves_at_its_stated_speed);
    RUN(the_eye_s_tetrad_and_the_aberration_formula_agree);
    RUN(bad_motions_are_refused_naming_the_field);
    RUN(a_moving_eye_in_table_mode_matches_direct_mode_within_the_tracer_s_bar);
    RUN(the_uniform_sky_matches_its_closed_form_to_8_bit_rounding);
    RUN(a_moving_eye_sees_the_disk_s_g_times_its_doppler_factor);
    return CHECK_EXIT();
}
