/* table.h — private to src/core: the per-sample lookup the render loop calls
 * (sr_table_ray in symray.h is the public, fuller form of the same). Owns no
 * state; declared here so render.c need not fill a whole sr_ray_result for
 * every sample. Never allocates.
 */
#ifndef SR_TABLE_H
#define SR_TABLE_H

#include "symray.h"

/* The ray from the table's observer along unit direction d, e1 being the
 * observer's unit position vector (P / |P|). Returns its fate; when escaped,
 * fills sky (unit vector) and *swept (rad). *reason says why otherwise. */
sr_ray_status sr_table_sample(const sr_table *t, const double e1[3], const double d[3], double sky[3],
                              double *swept, sr_ray_reason *reason);

/* The same for n <= SR_TABLE_BATCH samples at once (faster: their
 * dependency chains overlap), bit for bit: fates into status, sky points
 * filled where escaped, swept angles where escaped (0 elsewhere). *worst
 * rises to the largest error estimate of the escaped samples' intervals.
 * stretch (NULL: not wanted) gets how the sky point moves as d does, what
 * a sample's footprint on a line sky needs (render.c): [0] = |dswept/dbeta|
 * (d turning in its ray's plane; 1 for straight lines, exact with the sky
 * at infinity), [1] = |sin swept| / sin beta (the plane turning about e1);
 * 0 where not escaped. */
#define SR_TABLE_BATCH 64
void sr_table_sample_batch(const sr_table *t, const double e1[3], int n, const double (*d)[3],
                           double (*sky)[3], double *swept, sr_ray_status *status, double *worst,
                           double (*stretch)[2]);

/* With a disk (the table's spec.disk): the crossings of z = 0 of the ray
 * along unit direction d whose fate and swept angle the table gave (status,
 * swept), into out (SR_MAX_CROSSINGS at most), each with its radius, or NaN
 * where the table keeps no radius (the ray is nowhere near the annulus
 * there); *b gets the ray's impact parameter. Returns how many, or -1 when
 * the table cannot answer for this ray (trace it). */
int sr_table_crossings(const sr_table *t, const double e1[3], const double d[3], sr_ray_status status,
                       double swept, sr_crossing *out, double *b);

/* sr_table_sample_batch plus each sample's crossings (sr_table_crossings'
 * answers: n[k] of them, or -1), in one pass over the batch. */
typedef struct {
    int n[SR_TABLE_BATCH];
    double b[SR_TABLE_BATCH];
    sr_crossing crossing[SR_TABLE_BATCH][SR_MAX_CROSSINGS];
} sr_table_disk_batch;

void sr_table_sample_batch_disk(const sr_table *t, const double e1[3], int n, const double (*d)[3],
                                double (*sky)[3], double *swept, sr_ray_status *status, double *worst,
                                sr_table_disk_batch *disk, double (*stretch)[2]);

/* Point stars (stars.c): the swept angle of the escaping ray at beta (rad,
 * from the direction to the hole) and its slope dswept/dbeta, from the
 * interval's polynomial (0; -1 where the table has no escaping ray), and
 * the beta whose ray sweeps target (swept falls from the shadow's edge to
 * 0 at beta = pi: one answer, or -1 when it lies closer to the edge than
 * the table resolves). */
int sr_table_swept_slope(const sr_table *t, double beta, double *swept, double *slope);
int sr_table_beta_for_swept(const sr_table *t, double target, double *beta);
/* A number no other table this process builds shares (a table's address
 * can be reused once it is freed: what is cached per table is keyed by this). */
uint64_t sr_table_serial(const sr_table *t);

#endif
