/* paper.c — `symray bench paper`: the stability experiment of Satoh et al.
 * (2001), Fig. 2 and 3, reproduced with the registry's own steppers, and the
 * report's README, into which bench/paper_figs.c writes the image figures
 * (Fig. 5/6, 8/9, 10) unless --no-figures.
 *
 * The experiment: rg = 10, a light ray launched from r = 15.8 at the angle
 * that winds around the photon sphere, H (which must stay 0) recorded over
 * 25,000 fixed steps, tau = 0.02 (Fig. 2) and 0.05 (Fig. 3), the paper's
 * explicit S4 against RK4 on the geodesic equation and the implicit
 * Gauss-Legendre method, global frame (the paper's 8-D state). Run with
 * pt = 1 (the tracer's normalisation) and with pt = 100, where tau = 0.05 is
 * 0.5 rg of path per step; H is quadratic in the momenta, so its errors scale
 * with pt^2 and |H|/pt^2 is the comparable number.
 *
 * The steppers are driven directly (integrator.h), not through the ray loop:
 * the paper's plot runs all 25,000 steps whatever the ray does, and the ray
 * loop would stop at the sky sphere or at capture. A run stops early only
 * when its stepper reports a breakdown (the horizon, H3's domain, a
 * non-converged implicit step, a non-finite state). Also run: the same
 * observer's ray just below b_c, which winds and then plunges, to show what
 * |H| does on the way to the horizon.
 *
 * Writes into --out (default docs/paper): paper_*.dat (the plotted H and
 * r), paper_scan.csv, paper_runs.csv, paper.gp, fig2.png, fig3.png,
 * plunge.png, README.md and the figures' PNGs. No globals; the work arrays
 * are allocated.
 */
#include <math.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench.h"
#include "integrator.h"
#include "options.h"

static const double PI = 3.14159265358979323846;

#define PAPER_RG 10.0
#define PAPER_R0 15.8
#define PAPER_STEPS 25000
/* Recorded rows: every step up to DENSE (pt = 100 passes the hole in the
 * first ~100 steps), then every BUCKET steps; a row keeps the max |H| over
 * the steps since the previous row. */
#define DENSE 200
#define BUCKET 25
#define N_ROWS (DENSE + PAPER_STEPS / BUCKET + 2)
#define N_METHODS 3
#define N_TAUS 2
#define N_PTS 2

static const char *const METHOD_NAMES[N_METHODS] = {"s4", "rk4", "gl4"};
static const char *const METHOD_LABELS[N_METHODS] = {"explicit symplectic S4 (paper)", "RK4, geodesic equation",
                                                     "implicit Gauss-Legendre GL4"};
static const double TAUS[N_TAUS] = {0.02, 0.05};
static const double PTS[N_PTS] = {1.0, 100.0};

typedef struct {
    double delta; /* b/b_c - 1 of the launch direction; b = b_c rg (1 + delta) */
    double inclination; /* orbit plane against the equator (rad) */
    double pt;
} launch;

typedef struct {
    long steps;            /* steps completed (PAPER_STEPS unless broken) */
    sr_step_status status; /* SR_STEP_OK, or why the stepper stopped */
    double h_max, h_final; /* max |H| and the last H (signed) */
    double r_min, r_final;
    long last_near;        /* last step with r < 2 rg: the winding is over after it */
    double seconds;        /* thread CPU time of the steps, median of repeats */
    long evaluations, iterations;
    /* recorded rows: step, r there, max |H| since the previous row */
    int rows;
    long row_step[N_ROWS];
    double row_r[N_ROWS], row_h[N_ROWS];
} paper_run;

static const char *step_status_name(sr_step_status s)
{
    switch (s) {
    case SR_STEP_OK: return "completed";
    case SR_STEP_H3_DOMAIN: return "H3 domain (k <= 0)";
    case SR_STEP_NO_CONVERGENCE: return "iteration did not converge";
    case SR_STEP_NON_FINITE: return "non-finite state";
    case SR_STEP_UNDERFLOW: return "step underflow";
    case SR_STEP_HORIZON: return "reached the horizon";
    }
    return "?";
}

/* The initial phase state (docs/physics.md, §3) of a ray from the eye at (r0, theta =
 * pi/2, phi = 0), heading inward at angle alpha from the outward radial with
 * b = b_c (1 + delta), its orbit plane turned about the x axis by the
 * inclination: n = (cos alpha, sin alpha cos i, sin alpha sin i) in the
 * hole's axes, so n_r = cos alpha, n_theta = -sin alpha sin i, n_phi =
 * sin alpha cos i; the momenta are scaled by pt. Returns -1 if no direction
 * from r0 has that b. */
static int initial_state(const launch *l, double ph[SR_DIM])
{
    const double rg = PAPER_RG, r0 = PAPER_R0, f = 1.0 - rg / r0;
    const double sa = SR_CRITICAL_B * rg * (1.0 + l->delta) * sqrt(f) / r0;
    if (!(sa <= 1.0))
        return -1;
    const double alpha = PI - asin(sa);
    const double n_r = cos(alpha), n_th = -sin(alpha) * sin(l->inclination), n_ph = sin(alpha) * cos(l->inclination);
    memset(ph, 0, sizeof(double) * SR_DIM);
    ph[SR_R] = r0;
    ph[SR_TH] = PI / 2;
    ph[SR_PT] = l->pt;
    ph[SR_PR] = -l->pt * n_r / f;
    ph[SR_PTH] = -l->pt * r0 * n_th / sqrt(f);
    ph[SR_PPH] = -l->pt * r0 * n_ph / sqrt(f);
    return 0;
}

/* Steps one run. record: fill the rows and the H statistics (one H per step);
 * otherwise only step (for timing). Returns the CPU seconds taken. */
static double step_run(const sr_method *m, const launch *l, double tau, long n_steps, int record, paper_run *out)
{
    const sr_system sys = {SR_FRAME_GLOBAL, PAPER_RG};
    sr_integration defaults;
    sr_integration_defaults(&defaults);
    const sr_step_params par = {defaults.tolerance, defaults.iteration_tolerance, defaults.max_iterations};
    const struct sr_method_ops *ops = m->ops;
    double ph[SR_DIM], y[SR_DIM];
    initial_state(l, ph);
    if (ops->to_native)
        ops->to_native(&sys, ph, y);
    else
        memcpy(y, ph, sizeof y);
    sr_step_counts counts = {0};
    double H = sr_hamiltonian(&sys, ph), bucket_h = fabs(H);
    if (record) {
        out->h_max = fabs(H);
        out->r_min = ph[SR_R];
        out->rows = 1;
        out->row_step[0] = 0;
        out->row_r[0] = ph[SR_R];
        out->row_h[0] = fabs(H);
        bucket_h = 0;
    }
    sr_step_status st = SR_STEP_OK;
    long n = 0;
    double t0 = bench_cpu_seconds();
    while (n < n_steps) {
        double h = tau;
        st = ops->step(&sys, &par, y, &h, NULL, &counts);
        if (st != SR_STEP_OK)
            break;
        n++;
        if (!record)
            continue;
        if (ops->to_phase)
            ops->to_phase(&sys, y, ph);
        else
            memcpy(ph, y, sizeof ph);
        H = sr_hamiltonian(&sys, ph);
        if (!isfinite(H)) {
            st = SR_STEP_NON_FINITE;
            break;
        }
        bucket_h = fmax(bucket_h, fabs(H));
        out->h_max = fmax(out->h_max, fabs(H));
        out->r_min = fmin(out->r_min, ph[SR_R]);
        if (ph[SR_R] < 2 * PAPER_RG)
            out->last_near = n;
        if ((n <= DENSE || n % BUCKET == 0) && out->rows < N_ROWS) {
            out->row_step[out->rows] = n;
            out->row_r[out->rows] = ph[SR_R];
            out->row_h[out->rows] = bucket_h;
            out->rows++;
            bucket_h = 0;
        }
    }
    double t = bench_cpu_seconds() - t0;
    if (record) {
        if (n > DENSE && n % BUCKET != 0 && out->rows < N_ROWS) { /* a broken run's last partial bucket */
            out->row_step[out->rows] = n;
            out->row_r[out->rows] = ph[SR_R];
            out->row_h[out->rows] = bucket_h;
            out->rows++;
        }
        out->steps = n;
        out->status = st;
        out->h_final = H;
        out->r_final = ph[SR_R];
        out->evaluations = counts.evaluations;
        out->iterations = counts.iterations;
    }
    return t;
}

static void do_run(const sr_method *m, const launch *l, double tau, int reps, paper_run *out)
{
    memset(out, 0, sizeof *out);
    step_run(m, l, tau, PAPER_STEPS, 1, out);
    double t[9];
    for (int i = 0; i < reps; i++)
        t[i] = step_run(m, l, tau, out->steps, 0, out);
    out->seconds = bench_median(t, (size_t)reps);
}

/* ------------------------------------------------------------- the launch */

/* The direction that winds longest: b just above b_c (an ingoing ray with
 * b > b_c turns back near the photon sphere after ~ln(1/delta)/(2 pi) turns;
 * below b_c it falls in). The scan walks delta = 10^(-k/2) down to 1e-15 in
 * four cases (pt = 1 and 100, the figures' orbit plane and one other) and
 * keeps the smallest delta for which every method completes all 25,000
 * steps at both taus with pt = 1 in the figures' plane; below it the fate is
 * decided by each method's own error (the knife edge: src/core/tracer.c). */
#define SCAN_MAX 30
#define N_CASES 4 /* pt = 1, 1, 100, 100; inclination: figures', other, figures', other */

typedef struct {
    double delta;
    long steps[N_CASES][N_METHODS][N_TAUS];
    sr_step_status status[N_CASES][N_METHODS][N_TAUS];
} scan_row;

static launch case_launch(int c, double delta, const double inclinations[2])
{
    launch l = {delta, inclinations[c % 2], c < 2 ? PTS[0] : PTS[1]};
    return l;
}

static int scan(const double inclinations[2], scan_row rows[SCAN_MAX], int *n_rows, double *chosen,
                paper_run *run)
{
    *n_rows = 0;
    *chosen = NAN;
    for (int k = 4; k <= SCAN_MAX; k++) {
        double delta = pow(10, -0.5 * k), ph[SR_DIM];
        launch l0 = case_launch(0, delta, inclinations);
        if (initial_state(&l0, ph) != 0)
            continue; /* b above the largest b seen from r0 */
        scan_row *row = &rows[(*n_rows)++];
        row->delta = delta;
        int all = 1;
        for (int c = 0; c < N_CASES; c++) {
            launch l = case_launch(c, delta, inclinations);
            for (int im = 0; im < N_METHODS; im++)
                for (int it = 0; it < N_TAUS; it++) {
                    memset(run, 0, sizeof *run);
                    step_run(sr_method_find(METHOD_NAMES[im]), &l, TAUS[it], PAPER_STEPS, 1, run);
                    row->steps[c][im][it] = run->steps;
                    row->status[c][im][it] = run->status;
                    if (c == 0)
                        all &= run->status == SR_STEP_OK;
                }
        }
        if (all)
            *chosen = delta;
    }
    return isnan(*chosen) ? -1 : 0;
}

/* ----------------------------------------------------------------- output */


/* One data file per case: step, then r and max |H| per method, on the
 * union of the methods' row steps (NaN where a method has no row: after
 * its run broke down, or at another run's partial last bucket). */
static int write_dat(const char *dir, const char *name, paper_run runs[N_METHODS], const launch *l, double tau)
{
    FILE *f = bench_open_out(dir, name);
    if (!f)
        return -1;
    fprintf(f, "# symray bench paper: rg = %g, r0 = %g, delta = %.3g, pt = %g, tau = %g, global frame\n", PAPER_RG,
            PAPER_R0, l->delta, l->pt, tau);
    fprintf(f, "# rows: every step to %d, then every %d; |H| is the max since the previous row\n# step", DENSE,
            BUCKET);
    for (int im = 0; im < N_METHODS; im++)
        fprintf(f, " r_%s absH_%s", METHOD_NAMES[im], METHOD_NAMES[im]);
    fprintf(f, "\n");
    int at[N_METHODS] = {0};
    for (;;) {
        long step = -1;
        for (int im = 0; im < N_METHODS; im++)
            if (at[im] < runs[im].rows && (step < 0 || runs[im].row_step[at[im]] < step))
                step = runs[im].row_step[at[im]];
        if (step < 0)
            break;
        fprintf(f, "%ld", step);
        for (int im = 0; im < N_METHODS; im++) {
            if (at[im] < runs[im].rows && runs[im].row_step[at[im]] == step) {
                fprintf(f, " %.6g %.4e", runs[im].row_r[at[im]], runs[im].row_h[at[im]]);
                at[im]++;
            } else {
                fprintf(f, " NaN NaN");
            }
        }
        fprintf(f, "\n");
    }
    fclose(f);
    return 0;
}

/* The plot of one data file: |H| (row 0) or r/rg (row 1) per method. */
static void plot_panel(FILE *g, const char *file, int row, int linear_r)
{
    static const char *const colour[N_METHODS] = {"#1f77b4", "#d62728", "#2ca02c"};
    if (row == 0)
        fprintf(g, "set logscale y\nset autoscale y\nset format y '10^{%%L}'\nset ylabel '|H|'\n");
    else if (linear_r)
        fprintf(g, "unset logscale y\nset yrange [0.95:1.65]\nset format y '%%.2f'\nset ylabel 'r / r_g'\n");
    else
        fprintf(g, "set logscale y\nset autoscale y\nset format y '%%g'\nset ylabel 'r / r_g'\n");
    fprintf(g, "plot ");
    for (int im = 0; im < N_METHODS; im++)
        fprintf(g, "%s'%s' using 1:(pos($%d)%s) with lines lw %s lc rgb '%s' title '%s'", im ? ", " : "", file,
                row == 0 ? 3 + 2 * im : 2 + 2 * im, row == 0 ? "" : "/10.0", im == 0 ? "2.5" : "1.5", colour[im],
                METHOD_LABELS[im]);
    fprintf(g, "\n");
}

static void write_gnuplot(FILE *g, const char *machine, double inclination, double delta)
{
    fprintf(g, "# paper.gp — written by `symray bench paper`; run in this directory: gnuplot paper.gp\n");
    fprintf(g, "set terminal pngcairo size 1400,1000 font 'DejaVu Sans,11'\n");
    fprintf(g, "set datafile missing 'NaN'\nset logscale y\nset grid\nset key below horizontal\n");
    fprintf(g, "pos(x) = (x > 0 ? x : NaN)\n");
    for (int fig = 0; fig < N_TAUS; fig++) {
        fprintf(g, "set output 'fig%d.png'\n", fig + 2);
        fprintf(g,
                "set multiplot layout 2,2 title \"Paper Fig. %d reproduced: |H| over 25,000 steps, r_g = 10, "
                "r_0 = 15.8, δ = b/b_c - 1 = %.3g, τ = %g, global frame, orbit plane %g° from the equator\\n%s, "
                "1 thread\"\n",
                fig + 2, delta, TAUS[fig], inclination, machine);
        for (int row = 0; row < 2; row++)
            for (int ip = 0; ip < N_PTS; ip++) {
                char file[64];
                snprintf(file, sizeof file, "paper_tau%g_pt%g.dat", TAUS[fig], PTS[ip]);
                if (row == 0)
                    fprintf(g, "set title 'p_t = %g: τ = %g is %g r_g of path per step%s'\n", PTS[ip], TAUS[fig],
                            TAUS[fig] * PTS[ip] / PAPER_RG, PTS[ip] != 1 ? " (|H| scales with p_t^2)" : "");
                else
                    fprintf(g, "set title 'p_t = %g: the ray (photon sphere 1.5 r_g, horizon 1 r_g)'\n", PTS[ip]);
                if (PTS[ip] != 1) /* the ray passes the hole in the first ~100 steps: log step axis */
                    fprintf(g, "set logscale x\nset xlabel 'step (log scale)'\nset xrange [1:%d]\n", PAPER_STEPS);
                else
                    fprintf(g, "unset logscale x\nset xlabel 'step'\nset xrange [0:%d]\n", PAPER_STEPS);
                plot_panel(g, file, row, 0);
            }
        fprintf(g, "unset multiplot\n");
    }
    fprintf(g, "set output 'plunge.png'\nunset logscale x\nset autoscale x\nset xlabel 'step'\n");
    fprintf(g,
            "set multiplot layout 2,2 title \"A ray just below b_c (δ = -1e-6) winds, then plunges: r_g = 10, "
            "r_0 = 15.8, p_t = 1, global frame, orbit plane %g° from the equator\\n%s, 1 thread\"\n",
            inclination, machine);
    for (int row = 0; row < 2; row++)
        for (int it = 0; it < N_TAUS; it++) {
            char file[64];
            snprintf(file, sizeof file, "paper_plunge_tau%g.dat", TAUS[it]);
            fprintf(g, "set title 'τ = %g%s'\n", TAUS[it], row == 0 ? ": |H| until the stepper stops at the horizon" : "");
            plot_panel(g, file, row, 1);
        }
    fprintf(g, "unset multiplot\n");
}

/* Growth of |H|: max over the run's last quarter / max over its first
 * quarter. A bounded error oscillates (growth <= 1 or so); a drift grows. */
static double growth(const paper_run *r)
{
    double first = 0, last = 0;
    for (int i = 1; i < r->rows; i++) {
        if (4 * r->row_step[i] <= r->steps)
            first = fmax(first, r->row_h[i]);
        if (4 * r->row_step[i] > 3 * r->steps)
            last = fmax(last, r->row_h[i]);
    }
    return first > 0 ? last / first : INFINITY;
}

/* Diverges: the stepper broke down (the ray reached the horizon, or the
 * method failed on the way), or |H| grew 10x over the run to more than
 * 1e-6 pt^2 (a drift large enough to matter, not rounding noise). */
static int diverges(const paper_run *r, double pt)
{
    if (r->status != SR_STEP_OK)
        return 1;
    return growth(r) > 10 && r->h_max > 1e-6 * pt * pt;
}

static const char *verdict(const paper_run *r, double pt)
{
    if (r->status == SR_STEP_HORIZON)
        return "**yes**: fell to the horizon";
    if (r->status != SR_STEP_OK)
        return "**broke down**";
    return diverges(r, pt) ? "**yes**: grows" : "no";
}

/* "all complete", or which runs of one scan case broke down and where. */
static void scan_cell(FILE *f, const scan_row *row, int c)
{
    int any = 0;
    for (int im = 0; im < N_METHODS; im++)
        for (int it = 0; it < N_TAUS; it++)
            if (row->status[c][im][it] != SR_STEP_OK) {
                fprintf(f, "%s%s τ=%g: %s at step %ld", any ? "; " : " ", METHOD_NAMES[im], TAUS[it],
                        row->status[c][im][it] == SR_STEP_HORIZON ? "horizon"
                        : row->status[c][im][it] == SR_STEP_NO_CONVERGENCE ? "no convergence"
                                                                             : "failed",
                        row->steps[c][im][it]);
                any = 1;
            }
    fprintf(f, "%s |", any ? "" : " all complete");
}

/* ------------------------------------------------------------- the report */

/* One report run: its settings, what it measured, and what its files need. */
typedef struct {
    const char *out;
    int quick, figures, reps;
    double inclination;          /* the figures' orbit plane against the equator (deg) */
    double incl[2], incl_deg[2]; /* the scan's two planes, the figures' first (rad, deg) */
    double chosen;               /* the launch: delta = b/b_c - 1 */
    launch plunge_launch;
    char machine[320], date[64];
    int n_rows; /* the scan's rows (none when --delta fixed the launch) */
    scan_row *rows;
    paper_run (*runs)[N_TAUS][N_METHODS]; /* Fig. 2/3: [pt][tau][method] */
    paper_run (*plunge)[N_METHODS];       /* the plunging ray: [tau][method] */
    int plotted;                          /* gnuplot drew fig2/fig3/plunge.png */
} paper_report;

/* The launch delta: fixed_delta, or the scan's (NAN). Returns a process exit code. */
static int choose_launch(paper_report *R, double fixed_delta)
{
    R->chosen = fixed_delta;
    if (isnan(fixed_delta) && scan(R->incl, R->rows, &R->n_rows, &R->chosen, &R->plunge[0][0]) != 0) {
        fprintf(stderr, "bench_paper: no launch completes 25,000 steps for every method\n");
        return 1;
    }
    launch l = {R->chosen, R->incl[0], 1.0};
    double ph[SR_DIM];
    if (initial_state(&l, ph) != 0) {
        fprintf(stderr, "bench_paper: delta %g: no direction from r0 = %g has b = b_c (1 + delta)\n", R->chosen,
                PAPER_R0);
        return 2;
    }
    fprintf(stderr, "bench_paper: launch delta = %.3g, inclination %g deg\n", R->chosen, R->inclination);
    return 0;
}

/* Every method on one launch and tau, into runs, and their data file. Returns 0 or -1. */
static int run_case(const paper_report *R, const launch *l, double tau, paper_run runs[N_METHODS],
                    const char *name)
{
    for (int im = 0; im < N_METHODS; im++)
        do_run(sr_method_find(METHOD_NAMES[im]), l, tau, R->reps, &runs[im]);
    return write_dat(R->out, name, runs, l, tau);
}

/* Fig. 2/3 at pt = 1 and pt = 100, then the plunging ray. Returns 0 or -1. */
static int run_experiments(paper_report *R)
{
    char name[64];
    for (int ip = 0; ip < N_PTS; ip++)
        for (int it = 0; it < N_TAUS; it++) {
            launch l = {R->chosen, R->incl[0], PTS[ip]};
            snprintf(name, sizeof name, "paper_tau%g_pt%g.dat", TAUS[it], PTS[ip]);
            if (run_case(R, &l, TAUS[it], R->runs[ip][it], name) != 0)
                return -1;
        }
    for (int it = 0; it < N_TAUS; it++) {
        snprintf(name, sizeof name, "paper_plunge_tau%g.dat", TAUS[it]);
        if (run_case(R, &R->plunge_launch, TAUS[it], R->plunge[it], name) != 0)
            return -1;
    }
    return 0;
}

/* paper_runs.csv: every run, the winding ones and the plunging ones. Returns 0 or -1. */
static int write_runs_csv(const paper_report *R)
{
    FILE *f = bench_open_out(R->out, "paper_runs.csv");
    if (!f)
        return -1;
    fprintf(f, "case,delta,inclination_deg,pt,tau,method,steps,status,cpu_ms,ns_per_step,evaluations,iterations,"
               "h_max,h_max_over_pt2,h_final,growth,r_min_over_rg,r_final_over_rg,last_step_below_2rg,diverges\n");
    for (int c = 0; c < N_PTS + 1; c++)
        for (int it = 0; it < N_TAUS; it++)
            for (int im = 0; im < N_METHODS; im++) {
                const paper_run *r = c < N_PTS ? &R->runs[c][it][im] : &R->plunge[it][im];
                double pt = c < N_PTS ? PTS[c] : 1.0;
                fprintf(f, "%s,%.3g,%g,%g,%g,%s,%ld,%s,%.3f,%.1f,%ld,%ld,%.3e,%.3e,%.3e,%.3g,%.4f,%.4f,%ld,%d\n",
                        c < N_PTS ? "winding" : "plunging", c < N_PTS ? R->chosen : R->plunge_launch.delta,
                        R->inclination, pt, TAUS[it], METHOD_NAMES[im], r->steps, step_status_name(r->status),
                        1e3 * r->seconds, r->steps ? 1e9 * r->seconds / r->steps : 0.0, r->evaluations,
                        r->iterations, r->h_max, r->h_max / (pt * pt), r->h_final, growth(r), r->r_min / PAPER_RG,
                        r->r_final / PAPER_RG, r->last_near, diverges(r, pt));
            }
    fclose(f);
    return 0;
}

/* paper_scan.csv: every run of the launch scan (none when --delta fixed it). Returns 0 or -1. */
static int write_scan_csv(const paper_report *R)
{
    if (!R->n_rows)
        return 0;
    FILE *f = bench_open_out(R->out, "paper_scan.csv");
    if (!f)
        return -1;
    fprintf(f, "delta,pt,inclination_deg,method,tau,steps,status\n");
    for (int k = 0; k < R->n_rows; k++)
        for (int c = 0; c < N_CASES; c++)
            for (int im = 0; im < N_METHODS; im++)
                for (int it = 0; it < N_TAUS; it++)
                    fprintf(f, "%.3g,%g,%g,%s,%g,%ld,%s\n", R->rows[k].delta, c < 2 ? PTS[0] : PTS[1],
                            R->incl_deg[c % 2], METHOD_NAMES[im], TAUS[it], R->rows[k].steps[c][im][it],
                            step_status_name(R->rows[k].status[c][im][it]));
    fclose(f);
    return 0;
}

/* paper.gp, and gnuplot run on it (R->plotted). Returns 0, or -1 if the script cannot be written. */
static int write_plots(paper_report *R)
{
    FILE *f = bench_open_out(R->out, "paper.gp");
    if (!f)
        return -1;
    write_gnuplot(f, R->machine, R->inclination, R->chosen);
    fclose(f);
    R->plotted = bench_gnuplot(R->out, "paper.gp") == 0;
    return 0;
}

/* ------------------------------------------------------------- the README */

/* The title and how the report was made. */
static void readme_header(FILE *f, const paper_report *R)
{
    fprintf(f, "# The paper reproduced: Fig. 2/3 (H over 25,000 steps)%s\n\n",
            R->figures ? ", Fig. 5/6 (render times), Fig. 8/9 and Fig. 10" : "");
    char build[320], load[64];
    bench_build(build, sizeof build);
    bench_load(load, sizeof load);
    fprintf(f, "Generated by `build/bench_paper` (`symray bench paper`) on %s: %s, single thread, %s; times are "
               "thread CPU time, the median of %d runs (%s at the start; the run's own thread counts about 1 of it). Regenerate "
               "with `build/bench_paper` from the repository root (`--no-figures`: Fig. 2/3 only).%s\n\n",
            R->date, R->machine, build, R->reps, load,
            R->figures ? " Sections: [Fig. 2/3](#what-the-paper-claims), [Fig. 5/6](#fig-5-and-6-the-sky-without-"
                         "and-with-the-hole), [Fig. 8/9](#fig-8-and-9-the-four-colour-sky), [Fig. 10](#fig-10-the-"
                         "nested-spacetime-zoomed)."
                       : "");
}

/* What the paper says of Fig. 2 and 3. */
static void readme_claims(FILE *f)
{
    fprintf(f, "## What the paper claims\n\n"
               "Satoh et al. (2001), §3.3, Fig. 2 and 3: a ray launched from r = 15.8 (rg = 10) \"at the angle "
               "called the turning-back angle\" (跳ね返り角), its Hamiltonian (which must stay 0) plotted over "
               "25,000 steps. At τ = 0.02 the implicit symplectic method and RK4 stay near zero and the explicit "
               "symplectic S4 fluctuates at about 1e-12; at τ = 0.05 \"only the Runge–Kutta computation's "
               "Hamiltonian diverges in the minus direction\", so RK4 \"can become unstable depending on the "
               "step\". Explicit S4 and RK4 took under 20 min (Fig. 2) and under 5 min (Fig. 3), the implicit "
               "method over 8 h and over 6 h (Mathematica at 16 digits, one R10000 CPU, timings the authors call "
               "imprecise): implicit ≥ 24× and ≥ 72× slower. The paper states neither its momentum normalisation "
               "nor the ray's orbit plane.\n\n");
}

/* The steppers, the launch direction, the normalisation, and Fig. 2/3. */
static void readme_what_we_ran(FILE *f, const paper_report *R)
{
    const double alpha_deg = 180 - asin(SR_CRITICAL_B * (1 + R->chosen) * sqrt(1 - 1 / 1.58) / 1.58) * 180 / PI;
    fprintf(f, "## What we ran\n\n"
               "The registry's own steppers — `s4` (the paper's method), `rk4` (on the geodesic equation), `gl4` "
               "(2-stage Gauss–Legendre, fixed-point iteration to 1e-14, at most 50 sweeps) — in the global frame "
               "(the paper's 8-D state), driven directly for 25,000 fixed steps: no sky sphere and no capture "
               "test, because the paper's plot runs all 25,000 steps whatever the ray does. A run stops early "
               "only when its stepper breaks down (the horizon, a non-converged iteration). H is evaluated after "
               "every step; the plots show it at every step up to step %d, then the max |H| over each %d steps, "
               "so no spike is lost. Orbit plane: inclined %g° to the equator.\n\n",
            DENSE, BUCKET, R->inclination);
    fprintf(f, "**The launch direction.** An ingoing ray with b just above b_c = (3√3/2) rg turns back near the "
               "photon sphere after about ln(1/δ)/(2π) turns (δ = b/b_c − 1); below b_c it falls in; from "
               "r = 1.58 rg no direction has δ above 3.8e-3. The paper's turning-back angle is this critical "
               "angle, and the closer to it, the longer the ray winds. We scan δ = 10^(−k/2) and launch the "
               "smallest δ for which all three methods complete 25,000 steps at both τ with pt = 1 in the figures' "
               "orbit plane (below it, "
               "whether the ray turns back is decided by each method's own error: the double-precision knife "
               "edge): **δ = %.3g**, α = %.6f° from the outward radial.",
            R->chosen, alpha_deg);
    const paper_run *a = &R->runs[0][0][0], *b = &R->runs[0][1][0];
    fprintf(f, " With pt = 1 the ray stays inside 2 rg until step %ld (τ = 0.02) and %ld (τ = 0.05), S4's "
               "count, and then recedes (r/rg in the lower panels): no light ray can stay near the hole for "
               "25,000 steps, so the rest of each plot is a ray flying away.\n\n",
            a->last_near, b->last_near);
    fprintf(f, "**The normalisation.** pt = 1 is the tracer's: τ = 0.05 is then 0.005 rg of path per step. With "
               "pt = 100, τ = 0.05 is 0.5 rg per step. H is quadratic in the momenta, so every H error scales "
               "with pt²: |H|/pt² is the comparable number (the terms of H are ~pt², so rounding alone leaves "
               "|H| ~ 1e-16 pt²). The pt = 100 panels use a logarithmic step axis: the ray passes the hole in "
               "its first ~100 steps.\n\n");
    if (R->plotted)
        fprintf(f, "![Fig. 2 reproduced](fig2.png)\n\n![Fig. 3 reproduced](fig3.png)\n\n");
}

/* The table of the Fig. 2/3 runs, and the scan's. */
static void readme_measured(FILE *f, const paper_report *R)
{
    fprintf(f, "## What we measured\n\n");
    fprintf(f, "| pt | τ | method | steps | end | max \\|H\\| | max \\|H\\|/pt² | H at the end | growth | r_min/rg "
               "| CPU ms | ns/step | diverges? |\n|---:|---:|---|---:|---|---:|---:|---:|---:|---:|---:|---:|---|\n");
    for (int ip = 0; ip < N_PTS; ip++)
        for (int it = 0; it < N_TAUS; it++)
            for (int im = 0; im < N_METHODS; im++) {
                const paper_run *r = &R->runs[ip][it][im];
                fprintf(f, "| %g | %g | %s | %ld | %s | %.1e | %.1e | %.1e | %.2g | %.4f | %.2f | %.0f | %s |\n",
                        PTS[ip], TAUS[it], METHOD_NAMES[im], r->steps, step_status_name(r->status), r->h_max,
                        r->h_max / (PTS[ip] * PTS[ip]), r->h_final, growth(r), r->r_min / PAPER_RG,
                        1e3 * r->seconds, r->steps ? 1e9 * r->seconds / r->steps : 0.0, verdict(r, PTS[ip]));
            }
    fprintf(f, "\n*growth*: max |H| over the run's last quarter / max over its first quarter. *diverges*: the "
               "stepper broke down (the ray fell to the horizon, or the method failed), or |H| grew more than "
               "10× over the run to above 1e-6 pt². CPU ms is for the steps the run took.\n\n");
    if (!R->n_rows)
        return;
    fprintf(f, "**Which rays turn back, by method** (the scan; every cell lists the runs that did not complete "
               "25,000 steps, τ = 0.02 and 0.05; above δ = 1e-9 only every decade is shown, the counts below are of "
               "every δ scanned, all in paper_scan.csv):\n\n| δ | pt = 1, %g° | pt = 1, %g° | pt = 100, %g° | "
               "pt = 100, %g° |\n|---:|---|---|---|---|\n",
            R->incl_deg[0], R->incl_deg[1], R->incl_deg[0], R->incl_deg[1]);
    for (int k = 0; k < R->n_rows; k++) {
        const scan_row *row = &R->rows[k];
        if (row->delta > 1.5e-9 && k % 2 == 0 && row->delta != R->chosen) /* every decade above 1e-9 */
            continue;
        fprintf(f, "| %.3g%s |", row->delta, row->delta == R->chosen ? " **(launched)**" : "");
        for (int c = 0; c < N_CASES; c++)
            scan_cell(f, row, c);
        fprintf(f, "\n");
    }
    fprintf(f, "\n");
}

/* How often each method's ray fell in or broke down over the whole scan. */
static void scan_failures(FILE *f, const paper_report *R)
{
    int broke[N_METHODS] = {0}, total = 0;
    for (int k = 0; k < R->n_rows; k++)
        for (int c = 0; c < N_CASES; c++)
            for (int im = 0; im < N_METHODS; im++)
                for (int it = 0; it < N_TAUS; it++) {
                    broke[im] += R->rows[k].status[c][im][it] != SR_STEP_OK;
                    total += im == 0;
                }
    fprintf(f, "  Over the whole scan (%d runs per method) s4 did not complete %d, rk4 %d, gl4 %d%s ", total,
            broke[0], broke[1], broke[2],
            broke[0] == 0 && broke[1] > 0
                ? ": in this form the paper's observation survives — at large steps near the knife edge RK4's "
                  "ray can fall in where the explicit S4's does not."
                : ".");
}

/* The claim "RK4 diverges at tau = 0.05", at each pt and over the whole scan. */
static void verdict_rk4(FILE *f, const paper_report *R)
{
    int rk_div = 0;
    for (int ip = 0; ip < N_PTS; ip++) {
        const paper_run *rk = &R->runs[ip][1][1], *s4 = &R->runs[ip][1][0];
        double p2 = PTS[ip] * PTS[ip];
        rk_div |= diverges(rk, PTS[ip]);
        fprintf(f, "- **\"RK4 diverges at τ = 0.05\", pt = %g**: %s. RK4: %s after %ld steps, max |H|/pt² %.1e, "
                   "growth %.2g; S4: %s, max |H|/pt² %.1e.\n",
                PTS[ip], diverges(rk, PTS[ip]) ? "**reproduced**" : "**not reproduced**",
                step_status_name(rk->status), rk->steps, rk->h_max / p2, growth(rk), step_status_name(s4->status),
                s4->h_max / p2);
    }
    if (R->n_rows)
        scan_failures(f, R);
    fprintf(f, "%s",
            rk_div ? "Where RK4's |H| runs away here, its ray fell into the hole: near the knife edge an error in "
                     "H shifts the ray's effective δ, a ray pushed below b_c plunges, and on the way to the "
                     "horizon every method's |H| blows up (below: Schwarzschild coordinates are singular there). "
                     "That is a wrong fate, not an instability of RK4 alone: which method falls in changes with "
                     "the orbit plane and δ (the scan table), and at pt = 1 in the figures' plane none does down to the "
                     "launched δ"
                   : "On a ray that turns back RK4's H error stays bounded at both steps and both normalisations: "
                     "RK4 is not symplectic, but one pass of a photon past the hole gives its drift no time to "
                     "grow, and once the ray recedes every method's error per step vanishes");
    if (rk_div)
        fprintf(f, " (δ = %.0e)", R->chosen);
    fprintf(f, ".\n");
}

/* The claim "S4 fluctuates at about 1e-12 at tau = 0.02". */
static void verdict_s4(FILE *f, const paper_report *R)
{
    const paper_run(*w)[N_METHODS] = R->runs[0]; /* pt = 1: [tau][method] */
    const paper_run *s4a = &w[0][0], *rka = &w[0][1];
    fprintf(f, "- **\"S4 fluctuates at about 1e-12 at τ = 0.02\"** (pt = 1): max |H| %.1e: %s. RK4's is %.1e "
               "(%.0f× %s), gl4's %.1e. At τ = 0.05: S4 %.1e, RK4 %.1e, gl4 %.1e. The explicit S4 has the "
               "largest H error of the three at pt = 1; its advantage is that the error stays bounded, which "
               "on a single pass of a photon the others' also do.\n",
            s4a->h_max, s4a->h_max < 3e-11 ? "the same order, holds" : "larger, does not hold", rka->h_max,
            rka->h_max < s4a->h_max ? s4a->h_max / rka->h_max : rka->h_max / s4a->h_max,
            rka->h_max < s4a->h_max ? "smaller" : "larger", w[0][2].h_max, w[1][0].h_max, w[1][1].h_max,
            w[1][2].h_max);
}

/* The claim "the implicit method stays near zero", at each pt. */
static void verdict_implicit(FILE *f, const paper_report *R)
{
    for (int ip = 0; ip < N_PTS; ip++) {
        const paper_run(*w)[N_METHODS] = R->runs[ip];
        int broke = 0;
        double g = 0;
        for (int it = 0; it < N_TAUS; it++) {
            broke |= w[it][2].status != SR_STEP_OK;
            g = fmax(g, growth(&w[it][2]));
        }
        fprintf(f, "- **\"The implicit method stays near zero\"**, pt = %g: gl4 max |H|/pt² %.1e (τ = 0.02), %.1e "
                   "(τ = 0.05), growth up to %.2g%s%s\n",
                PTS[ip], w[0][2].h_max / (PTS[ip] * PTS[ip]), w[1][2].h_max / (PTS[ip] * PTS[ip]), g,
                g > 10 ? " (an iteration stopped at a tolerance is only nearly symplectic: H drifts by about the "
                         "iteration's residual per step, consistent with a random walk, far below any accuracy that "
                         "matters)"
                       : "",
                broke ? "; a run ended early (table): at 0.2–0.5 rg per step the fixed-point iteration converges "
                        "slowly or not at all near the photon sphere (it contracts only while τ·pt·|∂F/∂y| < 1), "
                        "and the ray it computes can fall in."
                      : ".");
    }
}

/* The timing claims of Fig. 2 and 3: implicit >= 24x and >= 72x explicit. */
static void verdict_timing(FILE *f, const paper_report *R)
{
    for (int fig = 0; fig < N_TAUS; fig++) {
        const paper_run *e = &R->runs[0][fig][0], *g = &R->runs[0][fig][2], *k = &R->runs[0][fig][1];
        double ratio = (g->seconds / g->steps) / (e->seconds / e->steps);
        int need = fig == 0 ? 24 : 72;
        fprintf(f, "- **Fig. %d timing, implicit ≥ %d× explicit** (pt = 1, per step): gl4 %.0f ns, s4 %.0f ns, "
                   "rk4 %.0f ns: gl4/s4 = **%.2f×**, %s. gl4 took %.1f fixed-point sweeps (%.1f evaluations of "
                   "Hamilton's equations) per step.\n",
                fig + 2, need, 1e9 * g->seconds / g->steps, 1e9 * e->seconds / e->steps,
                1e9 * k->seconds / k->steps, ratio, ratio >= need ? "holds" : "does not hold here",
                g->steps ? (double)g->iterations / g->steps : 0.0, g->steps ? (double)g->evaluations / g->steps : 0.0);
    }
    fprintf(f, "\n  The ratio is a property of an implementation. Here a Gauss–Legendre step is 1 + 2·(sweeps) "
               "evaluations of Hamilton's equations, and from a good predictor a few sweeps reach 1e-14 at these "
               "steps; the paper's S4 in the 8-D frame is 3 × 9 flows with their sines, cosines and cube roots. "
               "The paper's implicit timings came from Mathematica, which we cannot rerun.\n");
}

/* The plunging ray: what large |H| looks like, and its table. */
static void readme_plunge(FILE *f, const paper_report *R)
{
    fprintf(f, "\n## Where large |H| does appear: a ray that plunges\n\n"
               "The same observer, δ = −1e-6, pt = 1: the ray winds about the photon sphere, then falls in. "
               "Every method's |H| grows by orders of magnitude on the way to r = rg, where Schwarzschild "
               "coordinates are singular (pt²/(2f) and pr ~ 1/f blow up), until its stepper stops at the "
               "horizon. A curve that runs away like the paper's RK4 curve is what a plunging ray looks like. "
               "The sign at the end (the paper's ran away negative):");
    for (int it = 0; it < N_TAUS; it++)
        for (int im = 0; im < N_METHODS; im++)
            fprintf(f, "%s %s τ = %g %s", it || im ? "," : "", METHOD_NAMES[im], TAUS[it],
                    R->plunge[it][im].h_final < 0 ? "negative" : "positive");
    fprintf(f, ".\n\n");
    if (R->plotted)
        fprintf(f, "![A plunging ray](plunge.png)\n\n");
    fprintf(f, "| τ | method | steps | end | max \\|H\\| | H at the end | r at the end / rg |\n"
               "|---:|---|---:|---|---:|---:|---:|\n");
    for (int it = 0; it < N_TAUS; it++)
        for (int im = 0; im < N_METHODS; im++) {
            const paper_run *r = &R->plunge[it][im];
            fprintf(f, "| %g | %s | %ld | %s | %.1e | %.1e | %.4f |\n", TAUS[it], METHOD_NAMES[im], r->steps,
                    step_status_name(r->status), r->h_max, r->h_final, r->r_final / PAPER_RG);
        }
    fprintf(f, "\nFiles: `paper_runs.csv` (every run), `paper_scan.csv` (the launch scan), `paper_*.dat` (the "
               "plotted series), `paper.gp` (the gnuplot script: `gnuplot paper.gp` in this directory).\n");
}

/* README.md: the claims, the runs, the verdicts computed from them, and
 * (unless --no-figures) the image figures. Returns 0 or -1. */
static int write_readme(const paper_report *R)
{
    FILE *f = bench_open_out(R->out, "README.md");
    if (!f)
        return -1;
    readme_header(f, R);
    readme_claims(f);
    readme_what_we_ran(f, R);
    readme_measured(f, R);
    fprintf(f, "## Does each claim hold here?\n\n");
    verdict_rk4(f, R);
    verdict_s4(f, R);
    verdict_implicit(f, R);
    verdict_timing(f, R);
    readme_plunge(f, R);
    if (R->figures && bench_paper_figures(R->out, R->quick, f) != 0) {
        fclose(f);
        return -1;
    }
    if (fclose(f) != 0) {
        perror("bench_paper: README.md");
        return -1;
    }
    return 0;
}

/* The report proper: the launch, the runs, the files. Returns a process exit code. */
static int run_report(paper_report *R, double fixed_delta)
{
    int code = choose_launch(R, fixed_delta);
    if (code != 0)
        return code;
    if (run_experiments(R) != 0 || write_runs_csv(R) != 0 || write_scan_csv(R) != 0 || write_plots(R) != 0 ||
        write_readme(R) != 0)
        return 1;
    printf("bench_paper: wrote %s/README.md, paper_runs.csv, paper_scan.csv, paper_*.dat%s%s\n", R->out,
           R->plotted ? ", fig2.png, fig3.png, plunge.png" : " (no plots: gnuplot failed)",
           R->figures ? ", fig5.png, fig6.png, fig8.png, fig9.png, fig10_rung*.png" : "");
    return 0;
}

/* ------------------------------------------------------------ the options */

typedef struct {
    int quick, no_figures;
    const char *out;
    double delta;       /* NAN: the scan chooses it */
    double inclination; /* deg */
    int help;
} paper_options;

#define FIELD(name) .offset = offsetof(paper_options, name)
static const cli_option option_rows[] = {
    {.name = "--quick", .kind = CLI_OPT_SWITCH, FIELD(quick),
     .help = "1 repeat, half-size figures, a sparser timing lattice"},
    {.name = "--no-figures", .kind = CLI_OPT_SWITCH, FIELD(no_figures), .help = "Fig. 2/3 only"},
    {.name = "--out", .metavar = "DIR", .kind = CLI_OPT_TEXT, FIELD(out),
     .help = "write the report here (default docs/paper)"},
    {.name = "--delta", .metavar = "D", .kind = CLI_OPT_NUMBER, FIELD(delta), .range = CLI_OPEN(-1, 1, NULL),
     .help = "fix the launch, b = b_c (1 + D), instead of the scan"},
    {.name = "--inclination", .metavar = "DEG", .kind = CLI_OPT_NUMBER, FIELD(inclination),
     .range = CLI_OPEN(-80, 80, "degrees"), .help = "tilt the orbit plane against the equator (default 0)"},
    CLI_OPTION_HELP(paper_options, help, 0),
};
#undef FIELD

static const cli_parser option_parser = {
    .command = "bench paper",
    CLI_ROWS(option_rows),
    .usage = "usage: symray bench paper [--quick] [--no-figures] [--out DIR] [--delta D] [--inclination DEG]\n\n"
             "The paper's Fig. 2/3 (H over 25,000 steps) and its image figures 5/6, 8/9 and 10 with\n"
             "render times per method; writes data, plots, PNGs and README.md to DIR (default docs/paper).\n"};

int symray_bench_paper_main(int argc, char **argv)
{
    paper_options opt = {.out = "docs/paper", .delta = NAN};
    int code = cli_options_read(&option_parser, argc - 1, argv + 1, &opt, &opt.help);
    if (code != CLI_CONTINUE)
        return code;
    if (bench_mkdir_p(opt.out) != 0) {
        perror(opt.out);
        return 1;
    }
    const double other = opt.inclination == 0 ? 30.0 : 0.0; /* the scan's second orbit plane (deg) */
    paper_report R = {
        .out = opt.out,
        .quick = opt.quick,
        .figures = !opt.no_figures,
        .reps = opt.quick ? 1 : 5,
        .inclination = opt.inclination,
        .incl = {opt.inclination * PI / 180, other * PI / 180},
        .incl_deg = {opt.inclination, other},
        .plunge_launch = {-1e-6, opt.inclination * PI / 180, 1.0},
    };
    /* the work arrays: ~17 kB a run */
    R.rows = calloc(SCAN_MAX, sizeof *R.rows);
    R.runs = calloc(N_PTS, sizeof *R.runs);
    R.plunge = calloc(N_TAUS, sizeof *R.plunge);
    if (!R.rows || !R.runs || !R.plunge) {
        fprintf(stderr, "bench_paper: out of memory\n");
        code = 1;
    } else {
        bench_machine(R.machine, sizeof R.machine);
        bench_date(R.date, sizeof R.date);
        code = run_report(&R, opt.delta);
    }
    free(R.rows), free(R.runs), free(R.plunge);
    return code;
}
