/* stars.h — private to src/core: the point stars a render draws (stars.c):
 * the window's star images, found once per render, and their light
 * screened over each row the render loop has drawn. The public part (a
 * star's images, for a caller or a test) is sr_star_images in symray.h.
 */
#ifndef SR_STARS_H
#define SR_STARS_H

#include "colour.h"

/* One image's light: its flux in linear sRGB, spread over the 5 x 5 pixels
 * round (x, y) by weights that sum to 1. */
typedef struct {
    int col0, top; /* the footprint's first column and row, full-image pixels */
    int row;       /* the centre's row, floor(y) - the window's y0 */
    float rgb[3];
    float wx[5], wy[5]; /* the footprint's weights per column and row (STAR_REACH = 2), normalised */
} star_splat;

typedef struct {
    star_splat *splat; /* n of them, by row (then by star: never the threads' order) */
    long n;
    long *row_start; /* ch + 1: the first splat of each window row */
    int x0, y0, cw, ch;
    float *scratch; /* a row's light per thread */
    int threads;
} star_field;

/* The star images of sky (none unless it has stars) that fall in the
 * scene's window, from table t (the deflection inverted per half-turn);
 * hidden ones (behind an opaque disk) left out. */
sr_status stars_prepare(const sr_scene *s, const sr_sky *sky, const sr_camera *cam, const sr_table *t, int threads,
                        star_field *field, sr_error *err);
/* A star's light at rest, brightness b (its magnitude's display peak),
 * spread over the point's footprint: STAR_GAIN b of luminance in all (at
 * camera.exposure 0), so a lone point's central pixel is about b. */
#define STAR_GAIN 2.3

/* Adds window row j's star light (linear sRGB) to light (cw x 3 floats);
 * *lo, *hi: the pixels touched (lo > hi: none). */
void stars_row_light(const star_field *field, int j, float *light, int *lo, int *hi);
/* Window row j's star light, screened over its drawn bytes. Thread-safe
 * across rows (each thread has its own scratch row). */
void stars_paint_row(const star_field *field, const sr_colour_table *colours, int j, uint8_t *row);
void stars_free(star_field *field);

#endif
