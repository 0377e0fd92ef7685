/* colour.c — light to pixels: the colour of a blackbody at temperature T
 * (Planck's law integrated against the CIE 1931 2-degree colour-matching
 * functions, then XYZ to linear sRGB), a table of it over T that a pixel
 * reads with one lookup, the exposure, the one tone curve and the sRGB
 * transfer to 8 bits. Owns no state but its constant tables, built once by
 * sr_colour_table_init (thread-safe); never allocates per pixel.
 * docs/physics.md, "Light and colour".
 */
#include <math.h>
#include <pthread.h>

#include "colour.h"

/* CIE 1931 2-degree standard observer, x-bar, y-bar, z-bar, 360-830 nm in
 * 10 nm steps (CIE 015:2004, Table T.4; the 1 nm table sampled every 10 nm). */
#define CIE_FIRST_NM 360.0
#define CIE_STEP_NM 10.0
#define CIE_ROWS 48
static const double CIE1931[CIE_ROWS][3] = {
    {0.0001299, 3.917e-06, 0.0006061}, /* 360 nm */
    {0.0004149, 1.239e-05, 0.001946}, /* 370 nm */
    {0.001368, 3.9e-05, 0.006450001}, /* 380 nm */
    {0.004243, 0.00012, 0.02005001}, /* 390 nm */
    {0.01431, 0.000396, 0.06785001}, /* 400 nm */
    {0.04351, 0.00121, 0.2074}, /* 410 nm */
    {0.13438, 0.004, 0.6456}, /* 420 nm */
    {0.2839, 0.0116, 1.3856}, /* 430 nm */
    {0.34828, 0.023, 1.74706}, /* 440 nm */
    {0.3362, 0.038, 1.77211}, /* 450 nm */
    {0.2908, 0.06, 1.6692}, /* 460 nm */
    {0.19536, 0.09098, 1.28764}, /* 470 nm */
    {0.09564, 0.13902, 0.8129501}, /* 480 nm */
    {0.03201, 0.20802, 0.46518}, /* 490 nm */
    {0.0049, 0.323, 0.272}, /* 500 nm */
    {0.0093, 0.503, 0.1582}, /* 510 nm */
    {0.06327, 0.71, 0.07824999}, /* 520 nm */
    {0.1655, 0.862, 0.04216}, /* 530 nm */
    {0.2904, 0.954, 0.0203}, /* 540 nm */
    {0.4334499, 0.9949501, 0.008749999}, /* 550 nm */
    {0.5945, 0.995, 0.0039}, /* 560 nm */
    {0.7621, 0.952, 0.0021}, /* 570 nm */
    {0.9163, 0.87, 0.001650001}, /* 580 nm */
    {1.0263, 0.757, 0.0011}, /* 590 nm */
    {1.0622, 0.631, 0.0008}, /* 600 nm */
    {1.0026, 0.503, 0.00034}, /* 610 nm */
    {0.8544499, 0.381, 0.00019}, /* 620 nm */
    {0.6424, 0.265, 4.999999e-05}, /* 630 nm */
    {0.4479, 0.175, 2e-05}, /* 640 nm */
    {0.2835, 0.107, 0.0}, /* 650 nm */
    {0.1649, 0.061, 0.0}, /* 660 nm */
    {0.0874, 0.032, 0.0}, /* 670 nm */
    {0.04677, 0.017, 0.0}, /* 680 nm */
    {0.0227, 0.00821, 0.0}, /* 690 nm */
    {0.01135916, 0.004102, 0.0}, /* 700 nm */
    {0.005790346, 0.002091, 0.0}, /* 710 nm */
    {0.002899327, 0.001047, 0.0}, /* 720 nm */
    {0.001439971, 0.00052, 0.0}, /* 730 nm */
    {0.0006900786, 0.0002492, 0.0}, /* 740 nm */
    {0.0003323011, 0.00012, 0.0}, /* 750 nm */
    {0.0001661505, 6e-05, 0.0}, /* 760 nm */
    {8.307527e-05, 3e-05, 0.0}, /* 770 nm */
    {4.150994e-05, 1.499e-05, 0.0}, /* 780 nm */
    {2.067383e-05, 7.4657e-06, 0.0}, /* 790 nm */
    {1.025398e-05, 3.7029e-06, 0.0}, /* 800 nm */
    {5.085868e-06, 1.8366e-06, 0.0}, /* 810 nm */
    {2.522525e-06, 9.1093e-07, 0.0}, /* 820 nm */
    {1.251141e-06, 4.5181e-07, 0.0}, /* 830 nm */
};

/* XYZ (D65 white) to linear sRGB (IEC 61966-2-1). */
static const double XYZ_TO_RGB[3][3] = {
    {3.2404542, -1.5371385, -0.4985314},
    {-0.9692660, 1.8760108, 0.0415560},
    {0.0556434, -0.2040259, 1.0572252},
};

void sr_blackbody_xyz(double T, double xyz[3])
{
    /* Planck's spectral radiance up to a constant: B = 1 / (lambda^5 (exp(c2 / (lambda T)) - 1)),
     * lambda in micrometres, c2 = hc/k = 14387.77 um K. */
    const double c2 = 14387.768775;
    xyz[0] = xyz[1] = xyz[2] = 0;
    if (!(T > 0))
        return;
    for (int i = 0; i < CIE_ROWS; i++) {
        double lam = (CIE_FIRST_NM + CIE_STEP_NM * i) * 1e-3; /* um */
        double x = c2 / (lam * T);
        double l5 = lam * lam * lam * lam * lam;
        double B = x > 700 ? 0.0 : 1.0 / (l5 * expm1(x));
        for (int k = 0; k < 3; k++)
            xyz[k] += B * CIE1931[i][k];
    }
}

void sr_xyz_to_linear_srgb(const double xyz[3], double rgb[3])
{
    for (int k = 0; k < 3; k++)
        rgb[k] = XYZ_TO_RGB[k][0] * xyz[0] + XYZ_TO_RGB[k][1] * xyz[1] + XYZ_TO_RGB[k][2] * xyz[2];
}

/* ------------------------------------------------------------ the table */

static sr_colour_table TABLE;
static pthread_once_t TABLE_ONCE = PTHREAD_ONCE_INIT;

static void build_table(void)
{
    sr_colour_table *t = &TABLE;
    t->log_t0 = log(SR_COLOUR_T_MIN);
    t->inv_dlog = (SR_COLOUR_ENTRIES - 1) / (log(SR_COLOUR_T_MAX) - t->log_t0);
    for (int i = 0; i < SR_COLOUR_ENTRIES; i++) {
        double T = exp(t->log_t0 + i / t->inv_dlog), xyz[3], rgb[3];
        sr_blackbody_xyz(T, xyz);
        sr_xyz_to_linear_srgb(xyz, rgb);
        t->log_y[i] = log(xyz[1]);
        for (int k = 0; k < 3; k++)
            t->chroma[i][k] = rgb[k] / xyz[1]; /* linear sRGB per unit luminance: slow in T */
    }
    for (int i = 0; i < SR_SRGB_ENTRIES; i++) {
        double c = (double)i / (SR_SRGB_ENTRIES - 1);
        double v = c <= 0.0031308 ? 12.92 * c : 1.055 * pow(c, 1.0 / 2.4) - 0.055;
        t->oetf[i] = (float)v;
    }
}

const sr_colour_table *sr_colour_table_get(void)
{
    pthread_once(&TABLE_ONCE, build_table);
    return &TABLE;
}

void sr_colour_table_init(void) { (void)sr_colour_table_get(); }

void sr_colour_blackbody(const sr_colour_table *t, double T, double scale, double rgb[3])
{
    sr_colour_blackbody_ln(t, log(T), scale, rgb);
}

static void blackbody_parts_ln(const sr_colour_table *t, double ln_T, sr_blackbody_parts *out)
{
    double u = (ln_T - t->log_t0) * t->inv_dlog;
    if (!(u > 0))
        u = 0; /* NaN, or colder than the table: its coldest colour, at its own (vanishing) luminance */
    int i = (int)u;
    if (i >= SR_COLOUR_ENTRIES - 1) {
        i = SR_COLOUR_ENTRIES - 2;
        u = SR_COLOUR_ENTRIES - 1;
    }
    double f = u - i;
    out->y = exp(t->log_y[i] + f * (t->log_y[i + 1] - t->log_y[i]));
    for (int k = 0; k < 3; k++)
        out->chroma[k] = t->chroma[i][k] + f * (t->chroma[i + 1][k] - t->chroma[i][k]);
}

void sr_colour_blackbody_parts(const sr_colour_table *t, double T, sr_blackbody_parts *out)
{
    blackbody_parts_ln(t, log(T), out);
}

void sr_colour_blackbody_ln(const sr_colour_table *t, double ln_T, double scale, double rgb[3])
{
    sr_blackbody_parts p;
    blackbody_parts_ln(t, ln_T, &p);
    sr_colour_blackbody_scaled(&p, scale, rgb);
}

double sr_colour_luminance(const sr_colour_table *t, double T)
{
    double rgb[3];
    sr_colour_blackbody(t, T, 1.0, rgb);
    /* Y from linear sRGB (the matrix's inverse's middle row) */
    return 0.2126729 * rgb[0] + 0.7151522 * rgb[1] + 0.0721750 * rgb[2];
}

float sr_tone(const sr_colour_table *t, double linear)
{
    if (!(linear > 0))
        return 0.0f;
    double c = -expm1(-linear); /* 1 - e^-x: linear for faint light, never past white */
    double u = c * (SR_SRGB_ENTRIES - 1);
    int i = (int)u;
    if (i >= SR_SRGB_ENTRIES - 1)
        return t->oetf[SR_SRGB_ENTRIES - 1];
    float f = (float)(u - i);
    return t->oetf[i] + f * (t->oetf[i + 1] - t->oetf[i]);
}

void sr_colour_toned(const sr_colour_table *t, double ln_T, double scale, float rgb[3])
{
    double light[3];
    sr_colour_blackbody_ln(t, ln_T, scale, light);
    for (int k = 0; k < 3; k++)
        rgb[k] = sr_tone(t, light[k]);
}
