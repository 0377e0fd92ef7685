/* precision.c — `symray bench precision`: the work-precision report.
 *
 * Every integrator of the registry, in every frame it supports, with every
 * step policy (fixed, hybrid; dopri5 is adaptive), swept over tau (or the
 * tolerance) on the fixed ray set (bench.h). For each configuration:
 * max and median angular error of the sky point against `exact`, wrong and
 * lost fates, us per ray (thread CPU time, median of repeats), steps and
 * evaluations per ray, max |H|. Then, for each accuracy target 1e-2 ..
 * 1e-10, the fastest configuration, with tau refined by bisection between
 * the sweep's points so that the cost at the target is measured rather than
 * read off a coarse grid.
 *
 * Writes into --out (default docs/precision): precision.csv (every point),
 * precision_plot.dat and precision.gp (gnuplot), precision_all.png,
 * precision_ordinary.png and README.md. Single thread; uses only the public
 * libsymray API; no globals (the families are allocated).
 */
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench.h"
#include "options.h"

static const double PI = 3.14159265358979323846;

#define N_TARGETS 9 /* 1e-2 .. 1e-10 */
#define MAX_FAMILIES 32
#define MAX_POINTS 80 /* per family: the sweep plus the refinements */
#define MAX_REPS 9
/* A pass over the set longer than this is timed once: its noise is already
 * small next to a shared machine's, and the full report must stay < 10 min. */
#define LONG_RUN_S 0.5
/* A sweep ends below this max error (every target is reached) or after this
 * many points without a 2x gain (a floor: rounding, or the tail's error). */
#define FLOOR_ERROR 3e-12
#define STALL_POINTS 4

/* --------------------------------------------------------------- results */

typedef struct {
    int n;               /* rays */
    double max_error;    /* rad; a wrong or lost fate counts as pi */
    double median_error; /* over the rays exact says escape */
    double seconds;      /* thread CPU time of the subset, median of repeats */
    long steps, evaluations;
    double h_max;
    int wrong; /* escaped where exact says captured, or the reverse */
    int lost;  /* failed, max_steps or undecided: */
    int undecided, failed;
} subset;

typedef struct {
    double knob; /* tau, or the tolerance (adaptive) */
    int refined; /* a bisection point for the targets table */
    int reps;    /* timing passes */
    subset kind[BENCH_KINDS], all;
} point;

typedef struct {
    const sr_method *method;
    sr_frame frame;
    sr_step_policy step;
    int adaptive;
    int explicit_symplectic;
    char name[64];
    int n_points;
    point pts[MAX_POINTS];
} family;

typedef struct {
    int quick;
    int reps;
    double cap_us;    /* a sweep stops beyond this many us per ray */
    double ratio;     /* knob ratio between sweep points */
    int refine_iters; /* bisection steps per target */
} settings;

static double us_per_ray(const subset *s) { return s->n ? 1e6 * s->seconds / s->n : 0.0; }

static sr_integration config_of(const family *fam, double knob)
{
    sr_integration in;
    sr_integration_defaults(&in);
    in.method = fam->method;
    in.frame = fam->frame;
    in.step = fam->step;
    in.max_steps = 5000000;
    if (fam->adaptive) {
        in.tolerance = knob;
        in.tau = 0.1; /* the first step only */
    } else {
        in.tau = knob;
    }
    return in;
}

/* The pole rays are the global frame's hard case (the planar frame has no pole). */
static int uses_kind(const family *fam, int kind) { return kind != BENCH_POLE || fam->frame == SR_FRAME_GLOBAL; }

/* One pass over the set, timed per kind; with err != NULL also each ray's
 * error (pi for a wrong or lost fate) and the counts. */
static void pass(const family *fam, const sr_integration *in, const bench_ray_set *set, double seconds[BENCH_KINDS],
                 double *err, point *p)
{
    for (int kind = 0; kind < BENCH_KINDS; kind++) {
        seconds[kind] = 0;
        if (!uses_kind(fam, kind))
            continue;
        subset *s = &p->kind[kind];
        double t0 = bench_cpu_seconds();
        for (int i = set->first[kind]; i < set->first[kind] + set->count[kind]; i++) {
            const bench_ray *ray = &set->ray[i];
            sr_ray_result r;
            sr_trace_ray(in, &ray->setup, &r, NULL, NULL, NULL);
            if (!err)
                continue;
            s->n++;
            s->steps += r.steps;
            s->evaluations += r.evaluations;
            s->h_max = fmax(s->h_max, r.h_max);
            double e = PI;
            if (r.status == ray->want_status) {
                e = r.status == SR_RAY_ESCAPED ? bench_angle_between(r.sky, ray->want) : 0.0;
                if (!(e <= PI)) /* a NaN sky point: lost */
                    e = PI, s->lost++;
            } else if (r.status == SR_RAY_ESCAPED || r.status == SR_RAY_CAPTURED) {
                s->wrong++;
            } else {
                s->lost++;
                s->undecided += r.status == SR_RAY_UNDECIDED;
                s->failed += r.status == SR_RAY_FAILED;
            }
            err[i] = e;
        }
        seconds[kind] = bench_cpu_seconds() - t0;
    }
}

/* Max and median error of rays [first, first + count) of the set. */
static void error_stats(const bench_ray_set *set, const double *err, int first, int count, double *max_e,
                        double *median_e)
{
    double esc[BENCH_MAX_RAYS];
    int n = 0;
    *max_e = 0;
    for (int i = first; i < first + count; i++) {
        *max_e = fmax(*max_e, err[i]);
        if (set->ray[i].want_status == SR_RAY_ESCAPED)
            esc[n++] = err[i];
    }
    *median_e = n ? bench_median(esc, (size_t)n) : 0.0;
}

/* Measures one configuration: errors from one pass, each kind's time the
 * median of st->reps passes (one pass if it is long). */
static void measure(const family *fam, double knob, const bench_ray_set *set, const settings *st, point *p)
{
    const sr_integration in = config_of(fam, knob);
    double err[BENCH_MAX_RAYS], t[MAX_REPS][BENCH_KINDS];
    memset(p, 0, sizeof *p);
    p->knob = knob;
    pass(fam, &in, set, t[0], err, p);
    double total = 0;
    for (int k = 0; k < BENCH_KINDS; k++)
        total += t[0][k];
    p->reps = total < LONG_RUN_S ? st->reps : 1;
    for (int r = 1; r < p->reps; r++)
        pass(fam, &in, set, t[r], NULL, p);

    subset *a = &p->all;
    int n_used = 0;
    for (int k = 0; k < BENCH_KINDS; k++) {
        if (!uses_kind(fam, k))
            continue;
        subset *s = &p->kind[k];
        double v[MAX_REPS];
        for (int r = 0; r < p->reps; r++)
            v[r] = t[r][k];
        s->seconds = bench_median(v, (size_t)p->reps);
        error_stats(set, err, set->first[k], set->count[k], &s->max_error, &s->median_error);
        a->n += s->n;
        a->seconds += s->seconds;
        a->steps += s->steps;
        a->evaluations += s->evaluations;
        a->h_max = fmax(a->h_max, s->h_max);
        a->wrong += s->wrong;
        a->lost += s->lost;
        a->undecided += s->undecided;
        a->failed += s->failed;
        n_used = set->first[k] + set->count[k];
    }
    /* the kinds are contiguous and the one a frame may skip (pole) is last,
     * so the rays used are the prefix [0, n_used) */
    error_stats(set, err, 0, n_used, &a->max_error, &a->median_error);
}

/* A configuration reaches a target when every ray has the right fate and
 * every escaping ray's sky point is within the target. */
static int meets(const subset *s, double target) { return s->wrong == 0 && s->lost == 0 && s->max_error <= target; }

static double target_of(int j) { return pow(10, -2 - j); }

/* ------------------------------------------------------------- families */

/* only: NULL, or substrings of the family names to keep (the --only flags). */
static int selected(const char *name, const char *const *only, int n_only)
{
    if (n_only == 0)
        return 1;
    for (int i = 0; i < n_only; i++)
        if (strstr(name, only[i]))
            return 1;
    return 0;
}

static int build_families(family *fams, const char *const *only, int n_only)
{
    int n = 0;
    for (size_t i = 0; i < sr_method_count(); i++) {
        const sr_method *m = sr_method_at(i);
        if (m->flags & SR_METHOD_CLOSED_FORM)
            continue;
        int adaptive = (m->flags & SR_METHOD_ADAPTIVE) != 0;
        for (int fr = 0; fr < 2; fr++) {
            if (!(m->frames & (1u << fr)))
                continue;
            for (int sp = 0; sp < (adaptive ? 1 : 2); sp++) {
                if (n == MAX_FAMILIES)
                    return n;
                family *f = &fams[n++];
                memset(f, 0, sizeof *f);
                f->method = m;
                f->frame = (sr_frame)fr;
                f->step = sp ? SR_STEP_HYBRID : SR_STEP_FIXED;
                f->adaptive = adaptive;
                f->explicit_symplectic = (m->flags & SR_METHOD_EXPLICIT) && (m->flags & SR_METHOD_SYMPLECTIC);
                snprintf(f->name, sizeof f->name, "%s %s %s", m->name, sr_frame_name(f->frame),
                         adaptive ? "adaptive" : sr_step_policy_name(f->step));
                if (!selected(f->name, only, n_only))
                    n--;
            }
        }
    }
    return n;
}

static const char *knob_name(const family *f) { return f->adaptive ? "tolerance" : "tau"; }

static int cmp_knob_desc(const void *a, const void *b)
{
    double x = ((const point *)a)->knob, y = ((const point *)b)->knob;
    return x > y ? -1 : x < y;
}

/* The sweep: tau from 1 (tolerance from 1e-2) down by st->ratio until the
 * cost cap, the error floor, a stall, or the knob's limit. */
static void sweep(family *f, const bench_ray_set *set, const settings *st)
{
    double knob = f->adaptive ? 1e-2 : 1.0, best = INFINITY;
    int since_gain = 0;
    const double ratio = f->adaptive ? st->ratio * st->ratio * st->ratio : st->ratio; /* tolerance: ~h^5 */
    while (f->n_points < MAX_POINTS / 2) {
        if (f->adaptive ? knob < 0.99e-14 : knob < 1e-4)
            break;
        point *p = &f->pts[f->n_points++];
        measure(f, knob, set, st, p);
        double e = p->all.max_error;
        if (e < 0.5 * best)
            best = e, since_gain = 0;
        else if (best < 1e-3)
            since_gain++;
        if (us_per_ray(&p->all) > st->cap_us || (meets(&p->all, FLOOR_ERROR)) || since_gain >= STALL_POINTS)
            break;
        knob *= ratio;
    }
}

/* Cheapest measured point of f reaching target (NULL: none). */
static const point *cheapest(const family *f, double target)
{
    const point *best = NULL;
    for (int i = 0; i < f->n_points; i++) {
        const point *p = &f->pts[i];
        if (meets(&p->all, target) && (!best || p->all.seconds < best->all.seconds))
            best = p;
    }
    return best;
}

/* Bisects log(knob) between the largest knob reaching target and the next
 * larger one of the sweep (which does not) for the largest knob that does:
 * larger tau and larger tolerances are cheaper. Adds the points it measures. */
static void refine(family *f, double target, const bench_ray_set *set, const settings *st)
{
    qsort(f->pts, (size_t)f->n_points, sizeof f->pts[0], cmp_knob_desc);
    int ok = -1;
    for (int i = 0; i < f->n_points && ok < 0; i++)
        if (meets(&f->pts[i].all, target))
            ok = i;
    if (ok <= 0)
        return; /* not reached, or already the sweep's largest knob */
    double hi = f->pts[ok].knob, lo = f->pts[ok - 1].knob; /* hi reaches the target, lo does not */
    for (int it = 0; it < st->refine_iters && f->n_points < MAX_POINTS; it++) {
        double mid = sqrt(hi * lo);
        point *p = &f->pts[f->n_points++];
        measure(f, mid, set, st, p);
        p->refined = 1;
        if (meets(&p->all, target))
            hi = mid;
        else
            lo = mid;
    }
    qsort(f->pts, (size_t)f->n_points, sizeof f->pts[0], cmp_knob_desc);
}

/* Index of the family with the cheapest point at target among those that
 * pass `want` (NULL: any), or -1. */
static int fastest(const family *fams, int n, double target, int (*want)(const family *))
{
    int best = -1;
    double t = INFINITY;
    for (int i = 0; i < n; i++) {
        const point *p = cheapest(&fams[i], target);
        if (p && (!want || want(&fams[i])) && p->all.seconds / p->all.n < t) {
            t = p->all.seconds / p->all.n;
            best = i;
        }
    }
    return best;
}

static int is_explicit_symplectic(const family *f) { return f->explicit_symplectic; }
static int is_strictly_symplectic(const family *f) { return f->explicit_symplectic && f->step == SR_STEP_FIXED; }
static int is_other(const family *f) { return !f->explicit_symplectic; }

/* ----------------------------------------------------------------- output */


static int write_csv(const char *dir, const family *fams, int n)
{
    FILE *f = bench_open_out(dir, "precision.csv");
    if (!f)
        return -1;
    fprintf(f, "family,method,frame,step,knob_name,knob,refined,timing_reps,rays,max_error,median_error,wrong,lost,"
               "undecided,failed,us_per_ray,steps_per_ray,evals_per_ray,h_max");
    for (int k = 0; k < BENCH_KINDS; k++) {
        const char *kn = bench_kind_name((bench_kind)k);
        fprintf(f, ",%s_rays,%s_max_error,%s_median_error,%s_wrong,%s_lost,%s_us_per_ray", kn, kn, kn, kn, kn, kn);
    }
    fprintf(f, "\n");
    for (int i = 0; i < n; i++) {
        const family *fa = &fams[i];
        for (int j = 0; j < fa->n_points; j++) {
            const point *p = &fa->pts[j];
            const subset *a = &p->all;
            fprintf(f, "%s,%s,%s,%s,%s,%.6g,%d,%d,%d,%.4e,%.4e,%d,%d,%d,%d,%.3f,%.1f,%.1f,%.3e", fa->name,
                    fa->method->name, sr_frame_name(fa->frame), fa->adaptive ? "adaptive" : sr_step_policy_name(fa->step),
                    knob_name(fa), p->knob, p->refined, p->reps, a->n, a->max_error, a->median_error, a->wrong, a->lost,
                    a->undecided, a->failed, us_per_ray(a), (double)a->steps / a->n, (double)a->evaluations / a->n, a->h_max);
            for (int k = 0; k < BENCH_KINDS; k++) {
                const subset *s = &p->kind[k];
                if (s->n)
                    fprintf(f, ",%d,%.4e,%.4e,%d,%d,%.3f", s->n, s->max_error, s->median_error, s->wrong, s->lost,
                            us_per_ray(s));
                else
                    fprintf(f, ",0,,,,,");
            }
            fprintf(f, "\n");
        }
    }
    fclose(f);
    return 0;
}

/* One gnuplot data block per family (index i): max error and us per ray on
 * the whole set and on the ordinary rays; NaN where a fate was wrong or
 * lost (such a point has no error to plot). */
static int write_plot_data(const char *dir, const family *fams, int n)
{
    FILE *f = bench_open_out(dir, "precision_plot.dat");
    if (!f)
        return -1;
    for (int i = 0; i < n; i++) {
        const family *fa = &fams[i];
        fprintf(f, "# %s\n# knob max_error_all us_all max_error_ordinary us_ordinary\n", fa->name);
        for (int j = 0; j < fa->n_points; j++) {
            const point *p = &fa->pts[j];
            const subset *a = &p->all, *o = &p->kind[BENCH_ORDINARY];
            fprintf(f, "%.6g ", p->knob);
            if (a->wrong || a->lost)
                fprintf(f, "NaN NaN ");
            else
                fprintf(f, "%.4e %.4f ", fmax(a->max_error, 1e-16), us_per_ray(a));
            if (o->wrong || o->lost)
                fprintf(f, "NaN NaN\n");
            else
                fprintf(f, "%.4e %.4f\n", fmax(o->max_error, 1e-16), us_per_ray(o));
        }
        fprintf(f, "\n\n");
    }
    fclose(f);
    return 0;
}

static const char *method_colour(const sr_method *m)
{
    static const struct {
        const char *name, *colour;
    } table[] = {{"yoshida6-grouped", "#1f77b4"}, {"yoshida4-grouped", "#ff7f0e"}, {"suzuki5-grouped", "#2ca02c"},
                 {"s2", "#8c564b"},               {"s4", "#9467bd"},               {"rk4", "#d62728"},
                 {"gl4", "#17becf"},              {"dopri5", "#000000"},           {"kahanli6-grouped", "#e377c2"},
                 {"kahanli8-grouped", "#bcbd22"}};
    for (size_t i = 0; i < sizeof table / sizeof table[0]; i++)
        if (strcmp(table[i].name, m->name) == 0)
            return table[i].colour;
    return "#7f7f7f";
}

/* Whether a family has a point to plot: no wrong or lost ray on the subset. */
static int plottable(const family *f, int ordinary)
{
    for (int j = 0; j < f->n_points; j++) {
        const subset *s = ordinary ? &f->pts[j].kind[BENCH_ORDINARY] : &f->pts[j].all;
        if (!s->wrong && !s->lost)
            return 1;
    }
    return 0;
}

static void write_gnuplot(FILE *g, const family *fams, int n, const char *machine, int n_planar, int n_global)
{
    fprintf(g, "# precision.gp — written by `symray bench precision`; run in this directory: gnuplot precision.gp\n");
    fprintf(g, "set terminal pngcairo size 1500,950 font 'DejaVu Sans,11'\nset datafile missing 'NaN'\n");
    fprintf(g, "set logscale xy\nset format x '10^{%%L}'\nset format y '10^{%%L}'\nset grid xtics ytics mxtics\n");
    fprintf(g, "set xlabel 'max angular error of the sky point against exact (rad)'\n");
    fprintf(g, "set ylabel 'CPU time per ray (µs, thread CPU time, median of repeats)'\n");
    fprintf(g, "set key outside right top vertical spacing 1.05 font ',10'\nset xrange [1e-14:1]\n");
    for (int which = 0; which < 2; which++) {
        int shown = 0;
        for (int i = 0; i < n; i++)
            shown += plottable(&fams[i], which);
        fprintf(g, "set output '%s'\n", which == 0 ? "precision_all.png" : "precision_ordinary.png");
        if (which == 0) {
            fprintf(g, "set label 1 'goal 1e-4 rad, 20 µs' at 1e-4,20 point pt 3 ps 2.5 lc rgb '#e377c2' offset "
                       "1,-0.8\n");
            fprintf(g, "set label 2 'goal 1e-8 rad, 90 µs' at 1e-8,90 point pt 3 ps 2.5 lc rgb '#e377c2' offset "
                       "1,-0.8\n");
            fprintf(g, "set title \"Work-precision, all rays (planar %d, global %d with the pole rays): %d of %d "
                       "families; points with a wrong or lost fate are left out\\n%s, 1 thread\"\n",
                    n_planar, n_global, shown, n, machine);
        } else {
            fprintf(g, "unset label 1\nunset label 2\n");
            fprintf(g, "set title \"Work-precision, the %d ordinary rays only (time per ordinary ray): %d of %d "
                       "families\\n%s, 1 thread\"\n",
                    BENCH_N_ORDINARY, shown, n, machine);
        }
        fprintf(g, "plot ");
        int first = 1;
        for (int i = 0; i < n; i++) {
            const family *f = &fams[i];
            if (!plottable(f, which))
                continue;
            int planar = f->frame == SR_FRAME_PLANAR;
            int dt = f->adaptive ? 1 : f->step == SR_STEP_HYBRID ? 1 : planar ? 2 : 3;
            int ptype = f->adaptive ? 5 : planar ? (f->step == SR_STEP_HYBRID ? 7 : 6) : (f->step == SR_STEP_HYBRID ? 9 : 8);
            fprintf(g, "%s'precision_plot.dat' index %d using %d:%d with linespoints dt %d pt %d ps 0.8 lw %s lc rgb "
                       "'%s' title '%s'",
                    first ? "" : ", \\\n     ", i, which == 0 ? 2 : 4, which == 0 ? 3 : 5, dt, ptype,
                    planar ? "2" : "1.2", method_colour(f->method), f->name);
            first = 0;
        }
        fprintf(g, "\n");
    }
}

static void describe(char *out, size_t cap, const family *f, const point *p)
{
    if (f->adaptive)
        snprintf(out, cap, "`%s`, tol %.2g", f->name, p->knob);
    else
        snprintf(out, cap, "`%s`, τ %.3g", f->name, p->knob);
}

typedef struct {
    char machine[320], date[64], build[320], load_start[64], load_end[64];
    double wall_s, cpu_s;
} run_info;

static void write_readme(FILE *f, const family *fams, int n, const settings *st, const run_info *ri, int n_planar,
                         int n_global, int plotted)
{
    fprintf(f, "# Work-precision report\n\n");
    fprintf(f, "Generated by `build/bench_precision%s` (`symray bench precision%s`) on %s: %s, one thread; %s "
               "(the CMake Release build: -O2, no -march=native). Times are thread CPU time "
               "(CLOCK_THREAD_CPUTIME_ID), the median of %d passes over the set (one pass when a pass takes over "
               "%.1f s). The run took %.0f s of wall time and %.0f s of CPU (%s at the start, %s at the end; the "
               "run's own thread counts about 1 of it, and more on these 2 cores means other work shared the "
               "machine and the times are somewhat high). "
               "Re-run with `build/bench_precision` (under 10 min) or `build/bench_precision --quick` (under a "
               "minute: a coarser sweep, one pass, a lower cost cap).\n\n",
            st->quick ? " --quick" : "", st->quick ? " --quick" : "", ri->date, ri->machine, ri->build, st->reps,
            LONG_RUN_S, ri->wall_s, ri->cpu_s, ri->load_start, ri->load_end);
    fprintf(f, "## The ray set\n\n"
               "rg = 1, observer at r = 10 rg on the x axis, sky sphere R = 100 rg; α is the angle from the "
               "outward radial direction, α_c = π − β_c the critical one (β_c: the shadow's half-angle seen from "
               "the eye). %d ordinary rays with α uniform over (0, α_c); %d near-critical rays, δ = b/b_c − 1 "
               "log-spaced from 1e-1 to 1e-6; %d captured rays, δ from −1e-1 to −1e-6; orbit planes inclined "
               "10°–80°. The global frame also gets %d pole rays, whose orbit planes pass 1°, 0.1° and 0.01° "
               "from the north pole (α = 100°, 120°, 140°, 160°): planar %d rays, global %d. The reference is "
               "`exact` (the closed form, ≤ 1.4e-14 rad).\n\n",
            BENCH_N_ORDINARY, BENCH_N_CRITICAL, BENCH_N_CAPTURED, BENCH_N_POLE, n_planar, n_global);
    fprintf(f, "**Error.** The angle between the sky point and exact's. A ray whose fate differs from exact's "
               "counts as π: *wrong* (escaped where exact says captured, or the reverse) or *lost* (failed, "
               "max_steps, undecided). A configuration reaches a target only with no wrong or lost ray and every "
               "escaping ray within the target. µs per ray is the time of the whole set over its rays.\n\n");

    /* the goals */
    fprintf(f, "## The goals\n\n");
    const double goal_err[2] = {1e-4, 1e-8}, goal_us[2] = {20, 90};
    for (int g = 0; g < 2; g++) {
        double target = goal_err[g];
        int es = fastest(fams, n, target, is_explicit_symplectic), ot = fastest(fams, n, target, is_other);
        int ss = fastest(fams, n, target, is_strictly_symplectic);
        char d[160];
        if (es < 0) {
            fprintf(f, "- **max error ≤ %.0e rad at ≤ %.0f µs/ray, best explicit symplectic: not met** — no explicit "
                       "symplectic configuration reached %.0e.",
                    target, goal_us[g], target);
        } else {
            const point *p = cheapest(&fams[es], target);
            double us = us_per_ray(&p->all);
            describe(d, sizeof d, &fams[es], p);
            fprintf(f, "- **max error ≤ %.0e rad at ≤ %.0f µs/ray, best explicit symplectic: %s** — %s: %.1f µs/ray "
                       "(max error %.2e, %.0f steps/ray)%s.",
                    target, goal_us[g], us <= goal_us[g] ? "met" : "not met", d, us, p->all.max_error,
                    (double)p->all.steps / p->all.n, us <= goal_us[g] ? "" : ", over the goal");
            if (ss >= 0 && ss != es) {
                const point *q = cheapest(&fams[ss], target);
                describe(d, sizeof d, &fams[ss], q);
                fprintf(f, " With a fixed step (symplectic throughout): %s, %.1f µs/ray.", d, us_per_ray(&q->all));
            } else if (ss < 0) {
                fprintf(f, " With a fixed step (symplectic throughout): not reached.");
            }
            if (ot >= 0) {
                const point *q = cheapest(&fams[ot], target);
                double uo = us_per_ray(&q->all);
                describe(d, sizeof d, &fams[ot], q);
                if (uo < us)
                    fprintf(f, " **%s wins**: %.1f µs/ray, %.2f× faster.", d, uo, us / uo);
                else
                    fprintf(f, " The fastest other method, %s, takes %.1f µs/ray (%.2f× slower).", d, uo, uo / us);
            }
        }
        fprintf(f, "\n");
    }

    /* the winners table */
    fprintf(f, "\n## Fastest configuration for each accuracy target\n\n"
               "The cheapest measured configuration whose max error on the whole set is within the target, τ "
               "(or the tolerance) refined by bisection between the sweep's points. Near-critical rays have a "
               "double-precision floor of a few 1e-9 rad, so the last targets may be out of reach.\n\n");
    fprintf(f, "| target (rad) | fastest | µs/ray | steps/ray | max error | fastest explicit symplectic | µs/ray | "
               "ratio |\n|---:|---|---:|---:|---:|---|---:|---:|\n");
    for (int j = 0; j < N_TARGETS; j++) {
        double target = target_of(j);
        int w = fastest(fams, n, target, NULL), es = fastest(fams, n, target, is_explicit_symplectic);
        char d[160];
        fprintf(f, "| %.0e |", target);
        if (w < 0) {
            fprintf(f, " not reached | | | | not reached | | |\n");
            continue;
        }
        const point *p = cheapest(&fams[w], target);
        describe(d, sizeof d, &fams[w], p);
        fprintf(f, " %s | %.1f | %.0f | %.2e |", d, us_per_ray(&p->all), (double)p->all.steps / p->all.n,
                p->all.max_error);
        if (es < 0) {
            fprintf(f, " not reached | | |\n");
            continue;
        }
        const point *q = cheapest(&fams[es], target);
        describe(d, sizeof d, &fams[es], q);
        fprintf(f, " %s | %.1f | %.2f× |\n", d, us_per_ray(&q->all), us_per_ray(&q->all) / us_per_ray(&p->all));
    }
    fprintf(f, "\n*ratio*: the explicit symplectic configuration's time over the fastest's.\n\n");
    if (plotted)
        fprintf(f, "## Plots\n\nOne line per configuration family (method × frame × step policy), one point per τ "
                   "or tolerance; solid lines planar, dashed/dotted global; points with a wrong or lost fate are "
                   "left out (the CSV has them). Pink stars: the goals.\n\n"
                   "![work-precision, all rays](precision_all.png)\n\n"
                   "![work-precision, ordinary rays](precision_ordinary.png)\n\n");
    if (plotted) {
        int any = 0;
        for (int i = 0; i < n; i++)
            if (!plottable(&fams[i], 0))
                fprintf(f, "%s`%s`", any++ ? ", " : "Not in the all-rays plot, because at every τ they lose or misjudge "
                                                   "a ray (mostly near-critical rays left `undecided`, and in the global "
                                                   "frame the pole rays flagged `failed`/`pole`): ",
                        fams[i].name);
        if (any)
            fprintf(f, ".\n\n");
    }

    /* every family */
    fprintf(f, "## Every family at 1e-4 and 1e-8\n\n"
               "The cheapest measured point of each family (sweep or refinement) reaching the target on the whole "
               "set; the best max error the family reached at all; the largest max |H| seen.\n\n"
               "| family | 1e-4: knob | µs/ray | 1e-8: knob | µs/ray | best max error | at µs/ray | max \\|H\\| at "
               "that point |\n|---|---:|---:|---:|---:|---:|---:|---:|\n");
    for (int i = 0; i < n; i++) {
        const family *fa = &fams[i];
        fprintf(f, "| %s |", fa->name);
        for (int g = 0; g < 2; g++) {
            const point *p = cheapest(fa, goal_err[g]);
            if (p)
                fprintf(f, " %.3g | %.1f |", p->knob, us_per_ray(&p->all));
            else
                fprintf(f, " not reached | |");
        }
        const point *b = NULL;
        for (int j = 0; j < fa->n_points; j++) {
            const point *p = &fa->pts[j];
            if (!p->all.wrong && !p->all.lost && (!b || p->all.max_error < b->all.max_error))
                b = p;
        }
        if (b)
            fprintf(f, " %.2e | %.1f | %.1e |\n", b->all.max_error, us_per_ray(&b->all), b->all.h_max);
        else
            fprintf(f, " every point lost or misjudged a ray | | |\n");
    }
    fprintf(f, "\nFiles: `precision.csv` (every measured point, per ray kind too), `precision_plot.dat` and "
               "`precision.gp` (the plots: `gnuplot precision.gp` in this directory).\n");
}

/* ------------------------------------------------------------ the options */

typedef struct {
    int quick;
    const char *out;
    const char *only[MAX_FAMILIES];
    int n_only;
    int help;
} precision_options;

#define FIELD(name) .offset = offsetof(precision_options, name)
static const cli_option option_rows[] = {
    {.name = "--quick", .kind = CLI_OPT_SWITCH, FIELD(quick),
     .help = "coarser sweep, one timing pass, a lower cost cap (about a minute)"},
    {.name = "--out", .metavar = "DIR", .kind = CLI_OPT_TEXT, FIELD(out),
     .help = "write the report here (default docs/precision)"},
    {.name = "--only", .metavar = "NAME", .kind = CLI_OPT_LIST, FIELD(only),
     .count_offset = offsetof(precision_options, n_only), .cap = MAX_FAMILIES,
     .help = "keep the families whose name (\"method frame step\") contains NAME; repeatable"},
    CLI_OPTION_HELP(precision_options, help, 0),
};
#undef FIELD

static const cli_parser option_parser = {
    .command = "bench precision",
    CLI_ROWS(option_rows),
    .usage = "usage: symray bench precision [--quick] [--out DIR] [--only NAME]...\n\n"
             "The work-precision report: every integrator x frame x step policy x tau on the fixed ray set;\n"
             "writes precision.csv, the plots and README.md to DIR (default docs/precision).\n"
             "--only is for experiments: write them elsewhere with --out.\n"};

int symray_bench_precision_main(int argc, char **argv)
{
    precision_options opt = {.out = "docs/precision"};
    int code = cli_options_read(&option_parser, argc - 1, argv + 1, &opt, &opt.help);
    if (code != CLI_CONTINUE)
        return code;
    const char *out = opt.out;
    const settings st = opt.quick ? (settings){1, 1, 400.0, 0.5, 2} : (settings){0, 3, 5000.0, M_SQRT1_2, 4};
    if (bench_mkdir_p(out) != 0) {
        perror(out);
        return 1;
    }
    double t0 = bench_wall_seconds(), c0 = bench_cpu_seconds();
    run_info ri;
    bench_load(ri.load_start, sizeof ri.load_start);
    bench_ray_set *set = malloc(sizeof *set);
    family *fams = calloc(MAX_FAMILIES, sizeof *fams);
    if (!set || !fams) {
        fprintf(stderr, "bench_precision: out of memory\n");
        free(set), free(fams);
        return 1;
    }
    code = 1;
    if (bench_ray_set_build(set, (1u << BENCH_KINDS) - 1) != 0)
        goto done;
    int n_planar = set->n - set->count[BENCH_POLE], n_global = set->n;
    int n = build_families(fams, opt.only, opt.n_only);
    if (n == 0) {
        fprintf(stderr, "bench_precision: no family matches --only\n");
        code = 2;
        goto done;
    }
    for (int i = 0; i < n; i++) {
        sweep(&fams[i], set, &st);
        fprintf(stderr, "bench_precision: %-32s %2d points  [%.0f s]\n", fams[i].name, fams[i].n_points,
                bench_wall_seconds() - t0);
    }
    /* refine the contenders for each target: the three cheapest families, and
     * the cheapest explicit symplectic, fixed-step symplectic and other */
    for (int j = 0; j < N_TARGETS; j++) {
        double target = target_of(j);
        int cand[6], nc = 0;
        int used[MAX_FAMILIES] = {0};
        for (int r = 0; r < 3; r++) {
            int best = -1;
            double t = INFINITY;
            for (int i = 0; i < n; i++) {
                const point *p = cheapest(&fams[i], target);
                if (p && !used[i] && p->all.seconds / p->all.n < t)
                    t = p->all.seconds / p->all.n, best = i;
            }
            if (best >= 0)
                used[best] = 1, cand[nc++] = best;
        }
        int (*const kinds[3])(const family *) = {is_explicit_symplectic, is_strictly_symplectic, is_other};
        for (int k = 0; k < 3; k++) {
            int b = fastest(fams, n, target, kinds[k]);
            if (b >= 0 && !used[b])
                used[b] = 1, cand[nc++] = b;
        }
        for (int c = 0; c < nc; c++)
            refine(&fams[cand[c]], target, set, &st);
    }
    fprintf(stderr, "bench_precision: refined the targets  [%.0f s]\n", bench_wall_seconds() - t0);

    if (write_csv(out, fams, n) != 0 || write_plot_data(out, fams, n) != 0)
        goto done;
    bench_machine(ri.machine, sizeof ri.machine);
    bench_date(ri.date, sizeof ri.date);
    bench_build(ri.build, sizeof ri.build);
    FILE *g = bench_open_out(out, "precision.gp");
    if (!g)
        goto done;
    write_gnuplot(g, fams, n, ri.machine, n_planar, n_global);
    fclose(g);
    int plotted = bench_gnuplot(out, "precision.gp") == 0;
    FILE *f = bench_open_out(out, "README.md");
    if (!f)
        goto done;
    bench_load(ri.load_end, sizeof ri.load_end);
    ri.wall_s = bench_wall_seconds() - t0;
    ri.cpu_s = bench_cpu_seconds() - c0;
    write_readme(f, fams, n, &st, &ri, n_planar, n_global, plotted);
    fclose(f);
    printf("bench_precision: wrote %s/README.md, precision.csv%s (%.0f s)\n", out,
           plotted ? ", precision_all.png, precision_ordinary.png" : " (no plots: gnuplot failed)",
           bench_wall_seconds() - t0);
    code = 0;
done:
    free(set);
    free(fams);
    return code;
}
