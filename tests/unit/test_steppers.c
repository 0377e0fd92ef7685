/* test_steppers.c — the non-split steppers (rk4, gl4, dopri5) and the shared
 * Hamiltonian helpers, through the private contract in integrator.h only.
 * Expected values come from physics (H = 0 on light, H conserved, the
 * methods' orders) and from each other only as a sanity check (rk4 on the
 * geodesic equation against dopri5 on Hamilton's); the authoritative order
 * test against the closed form is written elsewhere. */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "check.h"
#include "integrator.h"

static const sr_method *const steppers[] = {&sr_method_rk4, &sr_method_gl4, &sr_method_dopri5};
#define N_STEPPERS (sizeof steppers / sizeof steppers[0])

/* local, so the test links with the stepper files alone */
static const char *frame_name(int f)
{
    return f == SR_FRAME_GLOBAL ? "global" : "planar";
}

static const sr_step_params tight = {1e-13, 1e-15, 100};

/* docs/physics.md, §3: a ray leaving a static observer at (r, th) along the unit local
 * direction (n_r, n_th, n_ph), normalised to pt = 1. */
static void null_ray(double rg, double r, double th, double n_r, double n_th, double n_ph, double y[SR_DIM])
{
    double f = 1.0 - rg / r;
    y[SR_T] = 0.0;
    y[SR_R] = r;
    y[SR_TH] = th;
    y[SR_PH] = 0.0;
    y[SR_PT] = 1.0;
    y[SR_PR] = -n_r / f;
    y[SR_PTH] = -r * n_th / sqrt(f);
    y[SR_PPH] = -r * sin(th) * n_ph / sqrt(f);
}

/* The reference ray: rg = 1, from r0 = 10 inward with impact parameter b = 4
 * (closest approach r ~ 3.3), back out to r ~ 16 by s = 20. Global: the same
 * ray in a plane tilted off the equator (th0 = 1.1, heading 0.7 rad from the
 * phi direction), so every pole term is exercised. */
static void reference_ray(sr_frame frame, double y[SR_DIM])
{
    const double rg = 1.0, r = 10.0, b = 4.0;
    double sa = b * sqrt(1.0 - rg / r) / r, ca = sqrt(1.0 - sa * sa);
    if (frame == SR_FRAME_PLANAR)
        null_ray(rg, r, M_PI / 2, -ca, 0.0, sa, y);
    else
        null_ray(rg, r, 1.1, -ca, sa * sin(0.7), sa * cos(0.7), y);
}

/* Integrates a canonical state over affine length s with n equal steps. */
static sr_step_status run_fixed(const sr_method *m, const sr_system *sys, const sr_step_params *par,
                                double y[SR_DIM], double s, long n, sr_step_counts *counts)
{
    double u[SR_DIM], h = s / (double)n;
    if (m->ops->to_native)
        m->ops->to_native(sys, y, u);
    else
        memcpy(u, y, sizeof u);
    for (long i = 0; i < n; i++) {
        sr_step_status st = m->ops->step(sys, par, u, &h, NULL, counts);
        if (st != SR_STEP_OK)
            return st;
    }
    if (m->ops->to_phase)
        m->ops->to_phase(sys, u, y);
    else
        memcpy(y, u, sizeof u);
    return SR_STEP_OK;
}

/* dopri5 over exactly s: adaptive steps, the last one landed with h_next = NULL. */
static sr_step_status run_dopri5(const sr_system *sys, double tol, double y[SR_DIM], double s,
                                 sr_step_counts *counts)
{
    const sr_step_params par = {tol, 1e-15, 100};
    double done = 0.0, h = 0.01, h_next = 0.0;
    while (done < s) {
        sr_step_status st;
        if (done + h >= s) {
            h = s - done;
            st = sr_method_dopri5.ops->step(sys, &par, y, &h, NULL, counts);
            done = s;
        } else {
            st = sr_method_dopri5.ops->step(sys, &par, y, &h, &h_next, counts);
            done += h;
            h = h_next;
        }
        if (st != SR_STEP_OK)
            return st;
    }
    return SR_STEP_OK;
}

/* Largest difference in where the ray is: r, and the angles (th, ph). */
static double position_error(const double a[SR_DIM], const double b[SR_DIM])
{
    double e = fabs(a[SR_R] - b[SR_R]), d = fabs(a[SR_TH] - b[SR_TH]), p = fabs(a[SR_PH] - b[SR_PH]);
    return fmax(e, fmax(d, p));
}

/* ------------------------------------------------------------ the registry */

TEST(rows_declare_what_the_brief_promises)
{
    CHECK(strcmp(sr_method_rk4.name, "rk4") == 0);
    CHECK(sr_method_rk4.order == 4 && sr_method_rk4.flags == SR_METHOD_EXPLICIT);
    CHECK(sr_method_rk4.ops->to_native && sr_method_rk4.ops->to_phase);
    CHECK(strcmp(sr_method_gl4.name, "gl4") == 0);
    CHECK(sr_method_gl4.order == 4 && sr_method_gl4.flags == (SR_METHOD_IMPLICIT | SR_METHOD_SYMPLECTIC));
    CHECK(!sr_method_gl4.ops->to_native && !sr_method_gl4.ops->to_phase);
    CHECK(strcmp(sr_method_dopri5.name, "dopri5") == 0);
    CHECK(sr_method_dopri5.order == 5 && sr_method_dopri5.flags == (SR_METHOD_EXPLICIT | SR_METHOD_ADAPTIVE));
    for (size_t i = 0; i < N_STEPPERS; i++) {
        CHECK(steppers[i]->frames == (SR_FRAMES_PLANAR | SR_FRAMES_GLOBAL));
        CHECK(steppers[i]->summary && steppers[i]->summary[0]);
        CHECK(steppers[i]->ops && steppers[i]->ops->step);
    }
}

/* ------------------------------------------------------- Hamilton helpers */

/* dH/dy_i by central differences (relative step 1e-6). */
static double dH(const sr_system *sys, const double y[SR_DIM], int i)
{
    double u[SR_DIM], e = 1e-6 * (1.0 + fabs(y[i]));
    memcpy(u, y, sizeof u);
    u[i] = y[i] + e;
    double hp = sr_hamiltonian(sys, u);
    u[i] = y[i] - e;
    double hm = sr_hamiltonian(sys, u);
    return (hp - hm) / (2.0 * e);
}

static const int q_of[SR_DIM] = {SR_PT, SR_PR, SR_PTH, SR_PPH, SR_T, SR_R, SR_TH, SR_PH};

TEST(hamilton_rhs_matches_finite_differences_global)
{
    const sr_system sys = {SR_FRAME_GLOBAL, 1.0};
    const double y[SR_DIM] = {3.0, 2.7, 0.8, 1.3, 1.05, -0.6, 1.4, -2.2};
    double dy[SR_DIM];
    sr_hamilton_rhs(&sys, y, dy);
    for (int i = 0; i < SR_DIM; i++) {
        /* dq/ds = dH/dp, dp/ds = -dH/dq */
        double want = i < SR_PT ? dH(&sys, y, q_of[i]) : -dH(&sys, y, q_of[i]);
        CHECK_NEAR(dy[i], want, 1e-8 * (1.0 + fabs(want)));
    }
}

TEST(hamilton_rhs_matches_finite_differences_planar)
{
    const sr_system sys = {SR_FRAME_PLANAR, 1.0};
    const double y[SR_DIM] = {3.0, 2.7, 0.8, 1.3, 1.05, -0.6, 1.4, -2.2}; /* th, pth ignored */
    double dy[SR_DIM];
    sr_hamilton_rhs(&sys, y, dy);
    const int moved[] = {SR_R, SR_PH, SR_PR, SR_PT, SR_PPH};
    for (int j = 0; j < 5; j++) {
        int i = moved[j];
        double want = i < SR_PT ? dH(&sys, y, q_of[i]) : -dH(&sys, y, q_of[i]);
        CHECK_NEAR(dy[i], want, 1e-8 * (1.0 + fabs(want)));
    }
    /* t is not integrated in the plane; th and pth stay at pi/2 and 0 */
    CHECK(dy[SR_T] == 0.0 && dy[SR_TH] == 0.0 && dy[SR_PTH] == 0.0);
    /* and planar is the global frame on the equator with pth = 0 */
    const sr_system glob = {SR_FRAME_GLOBAL, 1.0};
    double ye[SR_DIM], dye[SR_DIM];
    memcpy(ye, y, sizeof ye);
    ye[SR_TH] = M_PI / 2;
    ye[SR_PTH] = 0.0;
    sr_hamilton_rhs(&glob, ye, dye);
    for (int j = 0; j < 3; j++)
        CHECK_NEAR(dy[moved[j]], dye[moved[j]], 1e-15 * (1.0 + fabs(dye[moved[j]])));
    CHECK_NEAR(sr_hamiltonian(&sys, y), sr_hamiltonian(&glob, ye), 1e-15);
}

TEST(null_ray_initial_state_has_zero_hamiltonian)
{
    const double dirs[][3] = {
        {1, 0, 0}, {-1, 0, 0}, {0.6, 0.0, 0.8}, {-0.36, 0.48, 0.8}, {0.1, -0.7, sqrt(1 - 0.01 - 0.49)}};
    const double radii[] = {1.6, 3.0, 10.0, 100.0};
    for (int f = 0; f < 2; f++) {
        const sr_system sys = {(sr_frame)f, 1.0};
        for (size_t i = 0; i < sizeof dirs / sizeof dirs[0]; i++)
            for (size_t j = 0; j < sizeof radii / sizeof radii[0]; j++) {
                double y[SR_DIM];
                if (f == SR_FRAME_PLANAR) { /* in the orbit plane: n_th = 0 */
                    double nph = sqrt(dirs[i][1] * dirs[i][1] + dirs[i][2] * dirs[i][2]);
                    null_ray(1.0, radii[j], M_PI / 2, dirs[i][0], 0.0, nph, y);
                } else {
                    null_ray(1.0, radii[j], 1.1, dirs[i][0], dirs[i][1], dirs[i][2], y);
                }
                CHECK_NEAR(sr_hamiltonian(&sys, y), 0.0, 1e-15);
            }
    }
}

/* ----------------------------------------------------------------- rk4 */

TEST(rk4_native_variables_round_trip)
{
    for (int f = 0; f < 2; f++) {
        const sr_system sys = {(sr_frame)f, 1.0};
        double p[SR_DIM], k[SR_DIM], back[SR_DIM];
        null_ray(1.0, 4.0, f == SR_FRAME_PLANAR ? M_PI / 2 : 0.9, -0.36, f ? 0.48 : 0.0,
                 f ? 0.8 : sqrt(1 - 0.36 * 0.36), p);
        p[SR_T] = 7.0;
        p[SR_PH] = 0.3;
        sr_method_rk4.ops->to_native(&sys, p, k);
        /* k^r = dr/ds = -f pr = n_r; k^t = pt/f */
        CHECK_NEAR(k[SR_PR], -0.36, 1e-15);
        CHECK_NEAR(k[SR_PT], 1.0 / (1.0 - 1.0 / 4.0), 1e-15);
        sr_method_rk4.ops->to_phase(&sys, k, back);
        for (int i = 0; i < SR_DIM; i++)
            CHECK_NEAR(back[i], p[i], 4e-16 * (1.0 + fabs(p[i])));
    }
}

/* ----------------------------------------------------- convergence order */

/* Observed order from the error at h and h/2 on the reference ray, s in
 * [0, 20], against dopri5 at tol 1e-13. */
static double observed_order(const sr_method *m, sr_frame frame, long n, double *e_coarse)
{
    const sr_system sys = {frame, 1.0};
    const double s = 20.0;
    double ref[SR_DIM], a[SR_DIM], b[SR_DIM];
    sr_step_counts cnt = {0, 0, 0};
    reference_ray(frame, ref);
    CHECK(run_dopri5(&sys, 1e-13, ref, s, &cnt) == SR_STEP_OK);
    reference_ray(frame, a);
    reference_ray(frame, b);
    CHECK(run_fixed(m, &sys, &tight, a, s, n, &cnt) == SR_STEP_OK);
    CHECK(run_fixed(m, &sys, &tight, b, s, 2 * n, &cnt) == SR_STEP_OK);
    double ea = position_error(a, ref), eb = position_error(b, ref);
    *e_coarse = ea;
    return log2(ea / eb);
}

TEST(rk4_and_gl4_converge_at_order_four)
{
    const sr_method *m[] = {&sr_method_rk4, &sr_method_gl4};
    for (int i = 0; i < 2; i++)
        for (int f = 0; f < 2; f++) {
            double e, p = observed_order(m[i], (sr_frame)f, 200, &e); /* h = 0.1, 0.05 */
            printf("     %-6s %-6s h = 0.1 -> 0.05: error %.3g, observed order %.3f\n", m[i]->name,
                   frame_name(f), e, p);
            CHECK(p >= 3.6 && p <= 4.4);
        }
}

TEST(dopri5_at_a_fixed_step_converges_at_order_five)
{
    for (int f = 0; f < 2; f++) {
        double e, p = observed_order(&sr_method_dopri5, (sr_frame)f, 100, &e); /* h = 0.2, 0.1 */
        printf("     dopri5 %-6s h = 0.2 -> 0.1 (h_next = NULL): error %.3g, observed order %.3f\n",
               frame_name(f), e, p);
        CHECK(p >= 4.6 && p <= 5.4);
    }
}

TEST(dopri5_error_follows_the_tolerance)
{
    for (int f = 0; f < 2; f++) {
        const sr_system sys = {(sr_frame)f, 1.0};
        double ref[SR_DIM], err[3];
        const double tols[3] = {1e-6, 1e-8, 1e-10};
        sr_step_counts cnt = {0, 0, 0};
        reference_ray((sr_frame)f, ref);
        CHECK(run_dopri5(&sys, 1e-13, ref, 20.0, &cnt) == SR_STEP_OK);
        for (int i = 0; i < 3; i++) {
            double y[SR_DIM];
            sr_step_counts c = {0, 0, 0};
            reference_ray((sr_frame)f, y);
            CHECK(run_dopri5(&sys, tols[i], y, 20.0, &c) == SR_STEP_OK);
            err[i] = position_error(y, ref);
            printf("     dopri5 %-6s tol %.0e: error %.3g (%ld evaluations, %ld rejected)\n", frame_name(f),
                   tols[i], err[i], c.evaluations, c.rejected);
            CHECK(err[i] < 1e3 * tols[i]);
        }
        /* two decades of tolerance buy one to three decades of error */
        for (int i = 0; i < 2; i++)
            CHECK(err[i] / err[i + 1] > 10.0 && err[i] / err[i + 1] < 1000.0);
    }
}

/* ------------------------------------------------------ conservation of H */

/* A timelike orbit (H = 1/2: the same flow, unit rest mass) bound between
 * r = 10 and r = 20 (rg = 1): at both turning points E^2 = f (1 + L^2/r^2),
 * so L^2 = (f2 - f1) / (f1/100 - f2/400), E^2 = f1 (1 + L^2/100). */
static void eccentric_orbit(double y[SR_DIM])
{
    const double f1 = 0.9, f2 = 0.95, L2 = (f2 - f1) / (f1 / 100.0 - f2 / 400.0);
    memset(y, 0, SR_DIM * sizeof y[0]);
    y[SR_R] = 10.0;
    y[SR_TH] = M_PI / 2;
    y[SR_PT] = sqrt(f1 * (1.0 + L2 / 100.0));
    y[SR_PPH] = -sqrt(L2);
}

/* H - 1/2 along n steps of h: its largest size, and its secular change =
 * |mean over the last tenth - mean over the first tenth| (each tenth spans
 * several radial periods, so the bounded oscillation averages out). */
typedef struct {
    double max, drift, r_lo, r_hi;
} h_record;

static h_record h_along_orbit(const sr_method *m, const sr_system *sys, double h, long n)
{
    double p[SR_DIM], u[SR_DIM], first = 0.0, last = 0.0;
    sr_step_counts cnt = {0, 0, 0};
    const sr_step_params par = {1e-10, 1e-15, 100};
    h_record rec = {0.0, 0.0, INFINITY, 0.0};
    eccentric_orbit(p);
    if (sys->frame == SR_FRAME_GLOBAL) { /* tilt the orbit plane: th0 = 1.1, same L^2 */
        double L2 = p[SR_PPH] * p[SR_PPH];
        p[SR_TH] = 1.1;
        p[SR_PPH] = -sqrt(L2) * sin(1.1) * cos(0.5);
        p[SR_PTH] = -sqrt(L2 - p[SR_PPH] * p[SR_PPH] / (sin(1.1) * sin(1.1)));
    }
    CHECK_NEAR(sr_hamiltonian(sys, p), 0.5, 1e-15);
    if (m->ops->to_native)
        m->ops->to_native(sys, p, u);
    else
        memcpy(u, p, sizeof u);
    for (long i = 0; i < n; i++) {
        double hh = h;
        if (m->ops->step(sys, &par, u, &hh, NULL, &cnt) != SR_STEP_OK) {
            CHECK(!"step failed on the bound orbit");
            break;
        }
        if (m->ops->to_phase)
            m->ops->to_phase(sys, u, p);
        else
            memcpy(p, u, sizeof p);
        double e = sr_hamiltonian(sys, p) - 0.5;
        rec.max = fmax(rec.max, fabs(e));
        if (i < n / 10)
            first += e / (double)(n / 10);
        if (i >= n - n / 10)
            last += e / (double)(n / 10);
        rec.r_lo = fmin(rec.r_lo, p[SR_R]);
        rec.r_hi = fmax(rec.r_hi, p[SR_R]);
    }
    rec.drift = fabs(last - first);
    return rec;
}

TEST(gl4_conserves_h_while_rk4_drifts)
{
    const double h = 4.0; /* 10,000 steps: about 77 radial periods, 130 steps each */
    for (int f = 0; f < 2; f++) {
        const sr_system sys = {(sr_frame)f, 1.0};
        h_record g = h_along_orbit(&sr_method_gl4, &sys, h, 10000);
        h_record k = h_along_orbit(&sr_method_rk4, &sys, h, 10000);
        printf("     %-6s gl4: max |H - 1/2| %.2e, secular drift %.2e (r in [%.2f, %.2f])\n", frame_name(f),
               g.max, g.drift, g.r_lo, g.r_hi);
        printf("     %-6s rk4: max |H - 1/2| %.2e, secular drift %.2e\n", frame_name(f), k.max, k.drift);
        CHECK(g.r_lo > 9.9 && g.r_lo < 10.1 && g.r_hi > 19.9 && g.r_hi < 20.1);
        /* gl4: an O(h^4) bounded oscillation (it is symplectic, H is not
         * quadratic, so not exact), with no secular part to speak of */
        CHECK(g.max < 1e-7);
        CHECK(g.drift < 0.02 * g.max);
        /* rk4: the secular part dominates and is far larger */
        CHECK(k.drift > 100.0 * g.drift);
        CHECK(k.drift > 0.1 * k.max);
    }
}

/* ------------------------------------------------------------- dopri5 */

TEST(dopri5_without_h_next_takes_exactly_h)
{
    const sr_system sys = {SR_FRAME_PLANAR, 1.0};
    const sr_step_params par = {1e-10, 1e-15, 100};
    double y[SR_DIM], z[SR_DIM], w[SR_DIM], h_next;
    sr_step_counts cnt = {0, 0, 0};
    reference_ray(SR_FRAME_PLANAR, y);
    memcpy(z, y, sizeof z);
    memcpy(w, y, sizeof w);
    /* with error control, tol 1e-10 will not take a step of 3 here ... */
    double h = 3.0;
    CHECK(sr_method_dopri5.ops->step(&sys, &par, w, &h, &h_next, &cnt) == SR_STEP_OK);
    CHECK(h < 3.0 && cnt.rejected > 0);
    /* ... without it, it takes exactly 3: 6 evaluations, no rejection */
    h = 3.0;
    cnt = (sr_step_counts){0, 0, 0};
    CHECK(sr_method_dopri5.ops->step(&sys, &par, y, &h, NULL, &cnt) == SR_STEP_OK);
    CHECK(h == 3.0);
    CHECK(cnt.rejected == 0 && cnt.evaluations == 6);
    /* and lands where the same length at tol 1e-13 does, to its own
     * 5th-order error (about 1e-6 here) */
    CHECK(run_dopri5(&sys, 1e-13, z, 3.0, &cnt) == SR_STEP_OK);
    printf("     one dopri5 step of 3.0 vs tol 1e-13 over the same length: |dr| %.2e, |dph| %.2e\n",
           fabs(y[SR_R] - z[SR_R]), fabs(y[SR_PH] - z[SR_PH]));
    CHECK_NEAR(y[SR_R], z[SR_R], 1e-5);
    CHECK_NEAR(y[SR_PH], z[SR_PH], 1e-5);
}

TEST(dopri5_rejects_and_reports_the_step_taken)
{
    const sr_system sys = {SR_FRAME_GLOBAL, 1.0};
    const sr_step_params par = {1e-10, 1e-15, 100};
    double y[SR_DIM], h = 5.0, h_next = 0.0;
    sr_step_counts cnt = {0, 0, 0};
    reference_ray(SR_FRAME_GLOBAL, y);
    CHECK(sr_method_dopri5.ops->step(&sys, &par, y, &h, &h_next, &cnt) == SR_STEP_OK);
    CHECK(cnt.rejected > 0 && h < 5.0 && h > 0.0);
    CHECK(h_next > 0.0 && h_next <= h); /* no growth right after a rejection */
    CHECK(cnt.evaluations == 1 + 6 * (cnt.rejected + 1));
    double h2 = h_next;
    sr_step_counts c2 = {0, 0, 0};
    CHECK(sr_method_dopri5.ops->step(&sys, &par, y, &h2, &h_next, &c2) == SR_STEP_OK);
    CHECK(h_next >= 0.9 * h2 && h_next <= 5.0 * h2); /* accepted: err <= 1 */
}

TEST(dopri5_step_floor_underflows)
{
    const sr_system sys = {SR_FRAME_PLANAR, 1.0};
    const sr_step_params par = {1e-10, 1e-15, 100};
    double y[SR_DIM], h = 1e-13, h_next;
    sr_step_counts cnt = {0, 0, 0};
    reference_ray(SR_FRAME_PLANAR, y);
    CHECK(sr_method_dopri5.ops->step(&sys, &par, y, &h, &h_next, &cnt) == SR_STEP_UNDERFLOW);
}

/* ------------------------------------------------------- the two frames */

TEST(planar_equals_global_on_the_equator_and_leaves_its_unused_slots)
{
    const sr_system planar = {SR_FRAME_PLANAR, 1.0}, global = {SR_FRAME_GLOBAL, 1.0};
    for (size_t i = 0; i < N_STEPPERS; i++) {
        double a[SR_DIM], b[SR_DIM];
        sr_step_counts cnt = {0, 0, 0};
        reference_ray(SR_FRAME_PLANAR, a); /* on the equator, pth = 0 */
        memcpy(b, a, sizeof b);
        a[SR_T] = 123.0; /* the planar frame must not touch t, th, pth */
        a[SR_TH] = 0.25;
        a[SR_PTH] = -7.0;
        CHECK(run_fixed(steppers[i], &planar, &tight, a, 20.0, 200, &cnt) == SR_STEP_OK);
        CHECK(run_fixed(steppers[i], &global, &tight, b, 20.0, 200, &cnt) == SR_STEP_OK);
        CHECK(a[SR_T] == 123.0 && a[SR_TH] == 0.25 && a[SR_PTH] == -7.0);
        CHECK_NEAR(a[SR_R], b[SR_R], 1e-12);
        CHECK_NEAR(a[SR_PH], b[SR_PH], 1e-12);
        CHECK_NEAR(a[SR_PR], b[SR_PR], 1e-12);
        CHECK_NEAR(b[SR_TH], M_PI / 2, 1e-14);
        CHECK(b[SR_T] > 20.0); /* global integrates t: dt/ds = pt/f > 1 */
    }
}

/* ----------------------------------------------------------- failures */

TEST(every_stepper_reports_the_horizon)
{
    /* radially inward from r = 1.5: r = 1 is reached at s = 0.5; a fixed
     * step of 0.8 crosses it */
    for (int f = 0; f < 2; f++) {
        const sr_system sys = {(sr_frame)f, 1.0};
        for (size_t i = 0; i < N_STEPPERS; i++) {
            double p[SR_DIM], u[SR_DIM], h = 0.8, h_next;
            sr_step_counts cnt = {0, 0, 0};
            null_ray(1.0, 1.5, f ? 1.0 : M_PI / 2, -1.0, 0.0, 0.0, p);
            if (steppers[i]->ops->to_native)
                steppers[i]->ops->to_native(&sys, p, u);
            else
                memcpy(u, p, sizeof u);
            sr_step_status st = steppers[i]->ops->step(&sys, &tight, u, &h, &h_next, &cnt);
            if (steppers[i]->flags & SR_METHOD_ADAPTIVE) {
                /* an adaptive stepper rejects a trial step through the
                 * horizon and takes a shorter one that stays outside */
                CHECK(st == SR_STEP_OK && u[SR_R] > 1.0 && h < 0.8);
            } else {
                CHECK(st == SR_STEP_HORIZON);
            }
            if (st != SR_STEP_HORIZON && !(steppers[i]->flags & SR_METHOD_ADAPTIVE))
                fprintf(stderr, "     %s %s: status %d\n", steppers[i]->name, frame_name(f), (int)st);
            u[SR_R] = 0.9; /* starting inside */
            h = 0.01;
            CHECK(steppers[i]->ops->step(&sys, &tight, u, &h, &h_next, &cnt) == SR_STEP_HORIZON);
        }
    }
}

TEST(every_stepper_reports_a_non_finite_state)
{
    for (int f = 0; f < 2; f++) {
        const sr_system sys = {(sr_frame)f, 1.0};
        for (size_t i = 0; i < N_STEPPERS; i++) {
            double y[SR_DIM], h = 0.1, h_next;
            sr_step_counts cnt = {0, 0, 0};
            reference_ray((sr_frame)f, y);
            y[SR_PR] = NAN;
            CHECK(steppers[i]->ops->step(&sys, &tight, y, &h, &h_next, &cnt) == SR_STEP_NON_FINITE);
        }
    }
}

TEST(gl4_reports_no_convergence_at_the_iteration_cap)
{
    const sr_system sys = {SR_FRAME_PLANAR, 1.0};
    const sr_step_params two = {1e-10, 1e-15, 2};
    double y[SR_DIM], h = 0.2;
    sr_step_counts cnt = {0, 0, 0};
    reference_ray(SR_FRAME_PLANAR, y);
    CHECK(sr_method_gl4.ops->step(&sys, &two, y, &h, NULL, &cnt) == SR_STEP_NO_CONVERGENCE);
    CHECK(cnt.iterations == 2 && cnt.evaluations == 5);
    reference_ray(SR_FRAME_PLANAR, y);
    cnt = (sr_step_counts){0, 0, 0};
    CHECK(sr_method_gl4.ops->step(&sys, &tight, y, &h, NULL, &cnt) == SR_STEP_OK);
    CHECK(cnt.evaluations == 1 + 2 * cnt.iterations);
    printf("     gl4 planar h = 0.2 at r = 10: %ld iterations to 1e-15\n", cnt.iterations);
}

int main(void)
{
    RUN(rows_declare_what_the_brief_promises);
    RUN(hamilton_rhs_matches_finite_differences_global);
    RUN(hamilton_rhs_matches_finite_differences_planar);
    RUN(null_ray_initial_state_has_zero_hamiltonian);
    RUN(rk4_native_variables_round_trip);
    RUN(rk4_and_gl4_converge_at_order_four);
    RUN(dopri5_at_a_fixed_step_converges_at_order_five);
    RUN(dopri5_error_follows_the_tolerance);
    RUN(gl4_conserves_h_while_rk4_drifts);
    RUN(dopri5_without_h_next_takes_exactly_h);
    RUN(dopri5_rejects_and_reports_the_step_taken);
    RUN(dopri5_step_floor_underflows);
    RUN(planar_equals_global_on_the_equator_and_leaves_its_unused_slots);
    RUN(every_stepper_reports_the_horizon);
    RUN(every_stepper_reports_a_non_finite_state);
    RUN(gl4_reports_no_convergence_at_the_iteration_cap);
    return CHECK_EXIT();
}
