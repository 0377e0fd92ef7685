/* colour.h — private to src/core: the blackbody colour table and the tone
 * curve (colour.c) that the disk and the sky shading read per sample. The
 * public part (what a caller or a test may ask) is in symray.h.
 */
#ifndef SR_COLOUR_H
#define SR_COLOUR_H

#include "symray.h"

/* The table spans these temperatures (K) in log steps; colder light is the
 * coldest colour at its own luminance, hotter the hottest colour's. */
#define SR_COLOUR_T_MIN 100.0
#define SR_COLOUR_T_MAX 1.0e6
#define SR_COLOUR_ENTRIES 4096
#define SR_SRGB_ENTRIES 4096

typedef struct {
    double log_t0, inv_dlog;
    double log_y[SR_COLOUR_ENTRIES];     /* ln Y(T), Planck's radiance up to one constant */
    double chroma[SR_COLOUR_ENTRIES][3]; /* linear sRGB per unit Y */
    float oetf[SR_SRGB_ENTRIES];         /* the sRGB transfer on [0, 1] */
} sr_colour_table;

/* Built on first use, shared, never freed (constant). */
const sr_colour_table *sr_colour_table_get(void);

/* Linear sRGB of a blackbody at T, scale x its luminance Y(T) (Y(T)
 * comes from Planck's law up to one constant; divide by Y(T_ref) to measure
 * against a reference). */
void sr_colour_blackbody(const sr_colour_table *t, double T, double scale, double rgb[3]);
/* The same from ln T (what a caller that already has ln T calls). */
void sr_colour_blackbody_ln(const sr_colour_table *t, double ln_T, double scale, double rgb[3]);
/* sr_colour_blackbody's two parts, for callers that draw one temperature
 * at many scales (a star's images): its chromaticity and its luminance at
 * scale 1; sr_colour_blackbody_scaled then gives sr_colour_blackbody's
 * very bits for any scale. */
typedef struct {
    double chroma[3], y;
} sr_blackbody_parts;
void sr_colour_blackbody_parts(const sr_colour_table *t, double T, sr_blackbody_parts *out);
static inline void sr_colour_blackbody_scaled(const sr_blackbody_parts *p, double scale, double rgb[3])
{
    const double y = p->y * scale;
    for (int k = 0; k < 3; k++)
        rgb[k] = p->chroma[k] * y;
}
double sr_colour_luminance(const sr_colour_table *t, double T);

/* The one tone curve: linear light to a display value in [0, 1], 1 - e^-x
 * then the sRGB transfer. */
float sr_tone(const sr_colour_table *t, double linear);
/* A blackbody's display colour: sr_tone of each channel of sr_colour_blackbody_ln. */
void sr_colour_toned(const sr_colour_table *t, double ln_T, double scale, float rgb[3]);

#endif
