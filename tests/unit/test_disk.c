/* test_disk.c — the disk's light, checked against physics written out here:
 * the closed-form Page-Thorne flux against the Page-Thorne integral done by
 * quadrature, its zero and peak; the redshift's limits and its Doppler
 * asymmetry; blackbody colours against the CIE's own illuminant A (a
 * 2856 K blackbody) and the Planckian locus; the colour table against the
 * direct integral; the tone curve's bounds; a disk pixel's colour from
 * the render's two shading tables against the closed-form chain. */
#include <math.h>
#include <stdlib.h>

#include "check.h"
#include "colour.h"
#include "disk.h"
#include "symray.h"

/* Circular prograde geodesics of Schwarzschild, r in M: E, L per unit mass, Omega. */
static double energy(double r) { return (1 - 2 / r) / sqrt(1 - 3 / r); }
static double angmom(double r) { return sqrt(r) / sqrt(1 - 3 / r); }
static double omega(double r) { return pow(r, -1.5); }
static double deriv(double (*f)(double), double r) /* 4th-order central difference */
{
    const double h = 1e-4 * r;
    return (-f(r + 2 * h) + 8 * f(r + h) - 8 * f(r - h) + f(r - 2 * h)) / (12 * h);
}

/* Page & Thorne (1974) eq. 15n: F(r) ~ (-Omega_r / (E - Omega L)^2) / sqrt(-g)
 * x int_{6}^{r} (E - Omega L) L_r dr, with sqrt(-g) = r in the equatorial
 * plane. Simpson's rule on 4000 panels, the integrand's root-like start at
 * r = 6 taken care of by the substitution r = 6 + t^2. */
static double page_thorne_integral(double r)
{
    const int n = 4000;
    const double tmax = sqrt(r - 6);
    double sum = 0;
    for (int i = 0; i <= n; i++) {
        double t = tmax * i / n, x = 6 + t * t;
        double f = x <= 6 ? 0 : (energy(x) - omega(x) * angmom(x)) * deriv(angmom, x) * 2 * t;
        sum += f * (i == 0 || i == n ? 1 : i % 2 ? 4 : 2);
    }
    double integral = sum * tmax / n / 3;
    double e_ol = energy(r) - omega(r) * angmom(r);
    return -deriv(omega, r) / (e_ol * e_ol) / r * integral;
}

TEST(the_closed_form_flux_is_the_page_thorne_integral_up_to_a_constant)
{
    double ratio0 = 0, worst = 0;
    for (double r = 6.5; r < 200; r *= 1.3) {
        double ratio = sr_page_thorne_flux(r) / page_thorne_integral(r);
        if (ratio0 == 0)
            ratio0 = ratio;
        worst = fmax(worst, fabs(ratio / ratio0 - 1));
    }
    if (worst > 1e-6)
        fprintf(stderr, "  the ratio varies by %.3g\n", worst);
    CHECK(worst < 1e-6);
}

TEST(the_flux_is_zero_at_the_isco_and_peaks_at_9_55_m)
{
    CHECK(sr_page_thorne_flux(6.0) == 0.0);
    CHECK(sr_page_thorne_flux(5.0) == 0.0);
    double best = 0, at = 0;
    for (double r = 6.01; r < 40; r += 0.001) {
        double f = sr_page_thorne_flux(r);
        if (f > best) {
            best = f;
            at = r;
        }
    }
    CHECK_NEAR(at, 9.55, 0.01);
    CHECK_NEAR(best, 1.0, 1e-9);
}

TEST(the_page_thorne_temperature_peaks_at_disk_temperature)
{
    sr_scene s;
    sr_scene_defaults(&s);
    s.disk.kind = SR_DISK_THIN;
    s.rg = 2.0; /* M = 1 */
    CHECK_NEAR(sr_disk_emitter_temperature(&s, 9.5475), s.disk.temperature, 1e-2);
    CHECK(sr_disk_emitter_temperature(&s, 6.0) == 0.0);
    CHECK(sr_disk_emitter_temperature(&s, 30) < sr_disk_emitter_temperature(&s, 15));
    s.disk.emission = SR_EMISSION_UNIFORM;
    CHECK(sr_disk_emitter_temperature(&s, 30) == s.disk.temperature);
}

TEST(redshift_limits_and_the_doppler_asymmetry)
{
    const double rg = 1;
    /* face on (lz = 0): gravitational and transverse only */
    CHECK_NEAR(sr_disk_redshift(rg, 6, 20, 0), sqrt(1 - 3 * 0.5 / 6) / sqrt(1 - 1.0 / 20), 1e-15);
    /* far from the hole and from the eye: no shift */
    CHECK_NEAR(sr_disk_redshift(rg, 1e8, 1e12, 0), 1.0, 1e-7);
    /* the approaching side (lz > 0: the photon carries the disk's sense of rotation) is blue */
    double b = 5;
    CHECK(sr_disk_redshift(rg, 6, 30, b) > 1.0 && sr_disk_redshift(rg, 6, 30, -b) < sr_disk_redshift(rg, 6, 30, 0));
    /* far out it is special relativity's Doppler factor for v = sqrt(M/r) along the line of sight,
     * up to the gravitational shift, O(M/r) = 5e-7 here */
    double r = 1e6, v = sqrt(0.5 / r), gamma = 1 / sqrt(1 - v * v);
    double lz = r; /* the photon leaves tangentially, along the motion */
    CHECK_NEAR(sr_disk_redshift(rg, r, 1e18, lz), 1 / (gamma * (1 - v)), 2e-6);
}

static void chromaticity(double T, double *x, double *y)
{
    double xyz[3];
    sr_blackbody_xyz(T, xyz);
    double sum = xyz[0] + xyz[1] + xyz[2];
    *x = xyz[0] / sum;
    *y = xyz[1] / sum;
}

TEST(blackbody_chromaticities_are_the_cie_ones)
{
    double x, y;
    chromaticity(2856, &x, &y); /* CIE illuminant A: x = 0.44757, y = 0.40745 */
    CHECK_NEAR(x, 0.44757, 5e-4);
    CHECK_NEAR(y, 0.40745, 5e-4);
    chromaticity(6500, &x, &y); /* the Planckian locus at 6500 K: (0.3135, 0.3236) */
    CHECK_NEAR(x, 0.3135, 5e-4);
    CHECK_NEAR(y, 0.3236, 5e-4);
    double lo, hi;
    chromaticity(1500, &lo, &y);
    chromaticity(30000, &hi, &y);
    CHECK(lo > 0.55 && hi < 0.26); /* red when cold, blue when hot */
}

TEST(the_colour_table_is_the_direct_integral)
{
    const sr_colour_table *t = sr_colour_table_get();
    double worst = 0;
    for (double T = 300; T < 500000; T *= 1.07) {
        double xyz[3], want[3], got[3];
        sr_blackbody_xyz(T, xyz);
        sr_xyz_to_linear_srgb(xyz, want);
        sr_colour_blackbody(t, T, 1.0, got);
        for (int k = 0; k < 3; k++)
            worst = fmax(worst, fabs(got[k] - want[k]) / xyz[1]);
    }
    if (worst > 3e-4)
        fprintf(stderr, "  worst %.3g of Y\n", worst);
    CHECK(worst < 3e-4); /* far below a step of 8 bits */
    /* a blackbody's luminance grows steeply with T: the brightness of a shift */
    CHECK(sr_colour_luminance(t, 12000) / sr_colour_luminance(t, 6000) > 4);
}

TEST(the_tone_curve_is_monotone_and_never_passes_white)
{
    const sr_colour_table *t = sr_colour_table_get();
    CHECK(sr_tone(t, 0) == 0.0f && sr_tone(t, -1) == 0.0f && sr_tone(t, NAN) == 0.0f);
    float last = 0;
    for (double v = 1e-6; v < 1e6; v *= 1.1) {
        float c = sr_tone(t, v);
        CHECK(c >= last && c <= 1.0f);
        last = c;
    }
    CHECK(last > 0.999f);
}

/* What a disk pixel shows, the long way: the closed-form T(r), the colour
 * table at g T, the exposure, the tone curve per channel. */
static void closed_form_display(const sr_scene *s, double scale, double r, double g, float out[3])
{
    const sr_colour_table *t = sr_colour_table_get();
    const double T = sr_disk_emitter_temperature(s, r);
    double light[3] = {0, 0, 0};
    if (T > 0)
        sr_colour_blackbody(t, g * T, scale, light);
    for (int k = 0; k < 3; k++)
        out[k] = sr_tone(t, light[k]);
}

TEST(the_shading_tables_give_the_closed_forms_colour_to_half_a_display_step)
{
    static const double temperatures[] = {500, 9000, 100000}, exposures[] = {-4, 0, 8};
    static const double inner[] = {3, 4.5}, outer[] = {15, 10000};
    double worst = 0, worst_light = 0;
    for (int e = 0; e < 2; e++)
        for (int a = 0; a < 3; a++)
            for (int x = 0; x < 3; x++)
                for (int w = 0; w < 2; w++) {
                    sr_scene s;
                    sr_scene_defaults(&s);
                    s.disk.kind = SR_DISK_THIN;
                    s.disk.emission = e ? SR_EMISSION_UNIFORM : SR_EMISSION_PAGE_THORNE;
                    s.disk.temperature = temperatures[a];
                    s.camera.exposure = exposures[x];
                    s.disk.inner = inner[w];
                    s.disk.outer = outer[w];
                    disk_shading *ds = malloc(sizeof *ds); /* ~60 kB */
                    CHECK(ds != NULL);
                    if (!ds)
                        return;
                    sr_disk_shading_init(&s, ds);
                    /* r from just outside the ISCO (the faint inner ring) out, log-spaced */
                    for (double dr = 1e-7; s.disk.inner + dr <= s.disk.outer; dr *= 1.05)
                        for (double g = 0.25; g <= 2.5; g *= 1.1) {
                            const double r = s.disk.inner + dr;
                            float want[3], got[3];
                            closed_form_display(&s, ds->scale, r, g, want);
                            sr_disk_display(ds, s.rg, r, g, got);
                            double lin[3], y_want = 0, y_got = 0;
                            sr_disk_light(ds, s.rg, r, g, lin);
                            const double T = sr_disk_emitter_temperature(&s, r);
                            if (T > 0)
                                y_want = ds->scale * sr_colour_luminance(ds->colours, g * T);
                            y_got = 0.2126729 * lin[0] + 0.7151522 * lin[1] + 0.0721750 * lin[2];
                            if (y_want > 1e-6)
                                worst_light = fmax(worst_light, fabs(y_got / y_want - 1));
                            for (int k = 0; k < 3; k++)
                                worst = fmax(worst, fabs(got[k] - want[k]));
                        }
                    free(ds);
                }
    fprintf(stderr, "  worst display error %.3g of white (%.3g steps of 8 bits); worst luminance %.3g\n", worst,
            worst * 255, worst_light);
    CHECK(worst * 255 < 0.5); /* a byte moves only where the closed form lies within this of a rounding edge */
    CHECK(worst_light < 1e-4);
}

/* The plane's first crossing: the height h(psi) = cos(psi) e1z +
 * sin(psi) e2z vanishes there (evaluated in long double; roots lie half a
 * turn apart, so the one in (0, pi] is the first), to the precision of psi
 * itself, near 0 too. */
TEST(the_first_crossing_of_the_plane_is_the_heights_first_root)
{
    unsigned long long st = 12345;
    double worst = 0;
    for (int k = 0; k < 200000; k++) {
        st = st * 6364136223846793005ull + 1442695040888963407ull;
        double a = ((st >> 11) * 0x1p-53) * 2 - 1;
        st = st * 6364136223846793005ull + 1442695040888963407ull;
        double b = ((st >> 11) * 0x1p-53) * 2 - 1;
        st = st * 6364136223846793005ull + 1442695040888963407ull;
        int scale = (int)(st >> 60); /* some components tiny: the ends of (0, pi] */
        if (scale < 3)
            a = ldexp(a, -10 * scale - 1);
        else if (scale < 6)
            b = ldexp(b, -10 * (scale - 3) - 1);
        double psi = sr_plane_first_crossing(a, b);
        CHECK(psi > 0 && psi <= 3.14159265358979323846);
        long double h = cosl(psi) * a + sinl(psi) * b, size = hypotl(a, b);
        double miss = (double)(fabsl(h) / size) / psi; /* relative to psi, as |dh/dpsi| = size */
        if (miss > worst)
            worst = miss;
    }
    if (worst > 4e-16)
        fprintf(stderr, "  worst miss %.3g of psi\n", worst);
    CHECK(worst <= 4e-16);
    const double pi = 3.14159265358979323846;
    CHECK(isnan(sr_plane_first_crossing(0, 0)));
    CHECK(sr_plane_first_crossing(0, 1) == pi); /* an eye in the plane: half a turn */
    CHECK(sr_plane_first_crossing(0, -1) == pi); /* either way round */
    CHECK_NEAR(sr_plane_first_crossing(1, 0), 0.5 * pi, 1e-16);
    CHECK_NEAR(sr_plane_first_crossing(1e-300, -1) / 1e-300, 1, 1e-15); /* heading down from just above */
    CHECK_NEAR(sr_plane_first_crossing(-1e-300, 1) / 1e-300, 1, 1e-15);
    CHECK_NEAR(sr_plane_first_crossing(1e-10, 1), pi - 1e-10, 4.5e-16); /* heading up: nearly half a turn */
}

int main(void)
{
    RUN(the_closed_form_flux_is_the_page_thorne_integral_up_to_a_constant);
    RUN(the_flux_is_zero_at_the_isco_and_peaks_at_9_55_m);
    RUN(the_page_thorne_temperature_peaks_at_disk_temperature);
    RUN(redshift_limits_and_the_doppler_asymmetry);
    RUN(blackbody_chromaticities_are_the_cie_ones);
    RUN(the_colour_table_is_the_direct_integral);
    RUN(the_tone_curve_is_monotone_and_never_passes_white);
    RUN(the_shading_tables_give_the_closed_forms_colour_to_half_a_display_step);
    RUN(the_first_crossing_of_the_plane_is_the_heights_first_root);
    return CHECK_EXIT();
}
