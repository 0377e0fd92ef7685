/* disk.h — private to src/core: the disk's shading that the render loop
 * calls per sample (disk.c). The physics a caller or a test may ask for
 * (flux, temperature, redshift) is public, in symray.h.
 */
#ifndef SR_DISK_H
#define SR_DISK_H

#include "colour.h"

/* The static eye's constants that every crossing's report reads (the
 * public sr_disk_report_ray works them out per call; a render, once). */
typedef struct {
    double M, inner, outer;
    double lapse;    /* sqrt(1 - rg / r_obs) */
    double lz_scale; /* L_z / E of the photon = lz_scale (e1 x d)_z */
} disk_eye;

void sr_disk_eye_init(const sr_scene *s, disk_eye *eye);

/* sr_disk_report_ray from the eye's constants: the same numbers, bit for bit. */
void sr_disk_report_from(const disk_eye *eye, const double e1[3], const double d[3], const sr_ray_result *res,
                         double doppler, sr_disk_report *out);

/* Entries of the two per-render tables below. */
#define SR_DISK_FLUX_ENTRIES 1024
#define SR_DISK_DISPLAY_ENTRIES 2048

/* What shading a scene's disk needs, worked out once per render: two
 * tables that take the libm calls off a disk pixel (docs/physics.md 11.3).
 * flux: page-thorne, F(r) / F_max / (s^6 (1 - s / s_isco)^2) against
 * s = sqrt(M / r), uniform from the annulus's outer edge to its inner
 * (smooth and positive: F falls as s^6 far out and has a double zero at
 * the ISCO); display: an opaque disk pixel's toned colour against ln(g T)
 * over the colour table's span, and the cells too bent for a line
 * (display_exact: cell i..i+1 is computed the long way). */
typedef struct {
    disk_eye eye;
    const sr_colour_table *colours;
    double scale; /* 2^exposure / Y(disk.temperature) */
    int page_thorne;
    double ln_t0; /* ln disk.temperature */
    double s_lo, inv_ds;
    double flux[SR_DISK_FLUX_ENTRIES];
    double ln_lo, inv_dln;
    float display[SR_DISK_DISPLAY_ENTRIES][3];
    unsigned char display_exact[SR_DISK_DISPLAY_ENTRIES];
} disk_shading;

/* The eye's constants always; the two tables only where the render shows
 * the disk's light (output image, emission page-thorne or uniform). */
void sr_disk_shading_init(const sr_scene *s, disk_shading *ds);

/* Linear sRGB of the light from the disk at radius r seen with shift g (a
 * blackbody at g T(r), its brightness included), scaled by the exposure. */
void sr_disk_light(const disk_shading *ds, double rg, double r, double g, double rgb[3]);

/* The display colour of an opaque disk pixel (its light alone, toned):
 * sr_tone of sr_disk_light, from the display table. */
void sr_disk_display(const disk_shading *ds, double rg, double r, double g, float rgb[3]);

/* The checker's paint at (r, phi) (display sRGB). */
void sr_disk_checker(double rg, double r, double phi, float rgb[3]);

#endif
