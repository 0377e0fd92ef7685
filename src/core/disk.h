/* disk.h — private to src/core: the disk's shading that the render loop
 * calls per sample (disk.c). The physics a caller or a test may ask for
 * (flux, temperature, redshift) is public, in symray.h.
 */
#ifndef SR_DISK_H
#define SR_DISK_H

#include "colour.h"

/* What shading a scene's disk needs, worked out once per render. */
typedef struct {
    const sr_colour_table *colours;
    double scale; /* 2^exposure / Y(disk.temperature) */
} disk_shading;

void sr_disk_shading_init(const sr_scene *s, disk_shading *ds);

/* Linear sRGB of the light from the disk at radius r seen with shift g (a
 * blackbody at g T(r), its brightness included), scaled by the exposure. */
void sr_disk_light(const sr_scene *s, const disk_shading *ds, double r, double g, double rgb[3]);

/* The checker's paint at (r, phi) (display sRGB). */
void sr_disk_checker(double rg, double r, double phi, float rgb[3]);

#endif
