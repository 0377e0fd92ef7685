/* bench_methods.c — speed against error for every integrator, single thread.
 *
 * The ray set (fixed, documented in the README): rg = 1, eye at r = 10, sky
 * sphere R = 100; 140 ordinary escaping rays with the angle from the outward
 * radial uniform over (0, pi - beta_c) (beta_c: the shadow's half-angle) and
 * 60 near-critical rays with delta = b/b_c - 1 log-spaced over 1e-1 .. 1e-6;
 * orbit planes inclined by a fixed spread of angles (none within 10 degrees
 * of a pole), so the global frame is exercised off its equator.
 *
 * Reports: ns per full step of every method in both frames (fixed tau), the
 * ratio targets of the tracer issue, then for every method, frame and step
 * policy the cheapest tau (or tolerance) reaching max sky error 1e-4 and
 * 1e-8 rad against `exact`, with us per ray (thread CPU time), and the
 * largest default-method tau meeting the accuracy bar 1e-8 max(1, 1e-5/delta).
 *
 * Run: build/bench_methods [--quick]
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "bench.h" /* the shared ray set (its ordinary and near-critical rays), timing */

#define N_ORDINARY BENCH_N_ORDINARY
#define N_CRITICAL BENCH_N_CRITICAL
#define N_RAYS (N_ORDINARY + N_CRITICAL)

typedef bench_ray_set ray_set;

static void build_ray_set(ray_set *set)
{
    if (bench_ray_set_build(set, 1u << BENCH_ORDINARY | 1u << BENCH_CRITICAL) != 0)
        exit(1);
}

typedef struct {
    double max_error, max_over_bar, us_per_ray, ns_per_step, steps_per_ray, evals_per_ray, h_max;
    int wrong;
} run_stats;

static run_stats run(const sr_integration *in, const ray_set *set)
{
    run_stats st = {0};
    long steps = 0, evals = 0;
    double t0 = bench_cpu_seconds();
    for (int k = 0; k < N_RAYS; k++) {
        sr_ray_result r;
        sr_trace_ray(in, &set->ray[k].setup, &r, NULL, NULL, NULL);
        steps += r.steps;
        evals += r.evaluations;
        if (r.h_max > st.h_max)
            st.h_max = r.h_max;
        if (r.status != SR_RAY_ESCAPED) {
            st.wrong++;
            st.max_error = INFINITY;
            st.max_over_bar = INFINITY;
            continue;
        }
        double e = bench_angle_between(r.sky, set->ray[k].want);
        double bar = 1e-8 * fmax(1.0, 1e-5 / fabs(set->ray[k].delta));
        st.max_error = fmax(st.max_error, e);
        st.max_over_bar = fmax(st.max_over_bar, e / bar);
    }
    double t = bench_cpu_seconds() - t0;
    st.us_per_ray = 1e6 * t / N_RAYS;
    st.ns_per_step = steps ? 1e9 * t / steps : 0;
    st.steps_per_ray = (double)steps / N_RAYS;
    st.evals_per_ray = (double)evals / N_RAYS;
    return st;
}

/* Median of `reps` timings of the same configuration (errors are identical). */
static run_stats run_median(const sr_integration *in, const ray_set *set, int reps)
{
    run_stats best[9];
    for (int i = 0; i < reps; i++)
        best[i] = run(in, set);
    for (int i = 1; i < reps; i++) /* insertion sort on time */
        for (int j = i; j > 0 && best[j].us_per_ray < best[j - 1].us_per_ray; j--) {
            run_stats t = best[j];
            best[j] = best[j - 1];
            best[j - 1] = t;
        }
    return best[reps / 2];
}

static sr_integration config(const sr_method *m, sr_frame fr, sr_step_policy step, double tau)
{
    sr_integration in;
    sr_integration_defaults(&in);
    in.method = m;
    in.frame = fr;
    in.step = step;
    in.tau = tau;
    in.max_steps = 5000000;
    return in;
}

int main(int argc, char **argv)
{
    int quick = argc > 1 && strcmp(argv[1], "--quick") == 0;
    int reps = quick ? 1 : 3;
    static ray_set set;
    build_ray_set(&set);
    printf("# symray integrator benchmark (single thread, thread CPU time, median of %d)\n\n", reps);
    printf("Ray set: rg = 1, eye r = 10, sky R = 100; %d ordinary + %d near-critical rays "
           "(delta 1e-1 .. 1e-6), inclined orbit planes.\n\n",
           N_ORDINARY, N_CRITICAL);

    /* ---- ns per full step, fixed tau = 0.05 ---- */
    printf("## ns per full step (fixed tau = 0.05)\n\n| method | planar | global |\n|---|---:|---:|\n");
    double ns[16][2] = {{0}};
    for (size_t i = 0; i < sr_method_count(); i++) {
        const sr_method *m = sr_method_at(i);
        if (m->flags & (SR_METHOD_CLOSED_FORM | SR_METHOD_ADAPTIVE))
            continue;
        printf("| %s |", m->name);
        for (int fr = 0; fr < 2; fr++) {
            if (!(m->frames & (1u << fr))) {
                printf(" — |");
                continue;
            }
            sr_integration in = config(m, (sr_frame)fr, SR_STEP_FIXED, 0.05);
            run_stats st = run_median(&in, &set, reps);
            ns[i][fr] = st.ns_per_step;
            printf(" %.1f |", st.ns_per_step);
        }
        printf("\n");
    }
    {
        const sr_method *m = sr_method_find("dopri5");
        sr_integration a = config(m, SR_FRAME_PLANAR, SR_STEP_FIXED, 0.05), b = a;
        a.tolerance = b.tolerance = 1e-10;
        b.frame = SR_FRAME_GLOBAL;
        printf("| dopri5 (tol 1e-10, per accepted step) | %.1f | %.1f |\n\n", run_median(&a, &set, reps).ns_per_step,
               run_median(&b, &set, reps).ns_per_step);
    }
    size_t iy4 = 0, is4 = 0, irk = 0;
    for (size_t i = 0; i < sr_method_count(); i++) {
        if (sr_method_at(i) == sr_method_find("yoshida4-grouped"))
            iy4 = i;
        if (sr_method_at(i) == sr_method_find("s4"))
            is4 = i;
        if (sr_method_at(i) == sr_method_find("rk4"))
            irk = i;
    }
    double q1 = ns[iy4][0] / ns[is4][1], q2 = ns[irk][0] / ns[irk][1];
    printf("Ratio targets (same run): planar yoshida4-grouped / global s4 per step = %.2f (target <= 0.45: %s); "
           "planar rk4 / global rk4 = %.2f (target <= 0.5: %s)\n\n",
           q1, q1 <= 0.45 ? "met" : "NOT met", q2, q2 <= 0.5 ? "met" : "NOT met");

    /* ---- cheapest configuration per accuracy target ---- */
    printf("## us per ray at max sky error 1e-4 and 1e-8 rad (cheapest tau of a sqrt(2) sweep)\n\n");
    printf("| method | frame | step | 1e-4: tau | us/ray | steps/ray | 1e-8: tau | us/ray | steps/ray |\n"
           "|---|---|---|---:|---:|---:|---:|---:|---:|\n");
    for (size_t i = 0; i < sr_method_count(); i++) {
        const sr_method *m = sr_method_at(i);
        if (m->flags & SR_METHOD_CLOSED_FORM)
            continue;
        for (int fr = 0; fr < 2; fr++) {
            if (!(m->frames & (1u << fr)))
                continue;
            int adaptive = (m->flags & SR_METHOD_ADAPTIVE) != 0;
            for (int sp = 0; sp < (adaptive ? 1 : 2); sp++) {
                double found_tau[2] = {NAN, NAN};
                run_stats found[2];
                const double targets[2] = {1e-4, 1e-8};
                for (int k = 0; k < 60; k++) {
                    double knob = adaptive ? pow(10, -3 - 0.5 * k) : 1.0 * pow(2, -0.5 * k);
                    sr_integration in = config(m, (sr_frame)fr, (sr_step_policy)sp, adaptive ? 0.1 : knob);
                    if (adaptive)
                        in.tolerance = knob;
                    if (adaptive && knob < 1e-14)
                        break;
                    run_stats st = run(&in, &set);
                    for (int t = 0; t < 2; t++)
                        if (isnan(found_tau[t]) && st.max_error <= targets[t]) {
                            found_tau[t] = knob;
                            found[t] = run_median(&in, &set, reps);
                        }
                    if (!isnan(found_tau[1]) || st.us_per_ray > (quick ? 2000 : 20000))
                        break;
                }
                printf("| %s | %s | %s |", m->name, sr_frame_name((sr_frame)fr),
                       adaptive ? "adaptive" : sr_step_policy_name((sr_step_policy)sp));
                for (int t = 0; t < 2; t++) {
                    if (isnan(found_tau[t]))
                        printf(" not reached | | |");
                    else
                        printf(" %s%.3g | %.1f | %.0f |", adaptive ? "tol " : "", found_tau[t], found[t].us_per_ray,
                               found[t].steps_per_ray);
                }
                printf("\n");
            }
        }
    }

    /* ---- the default: largest tau meeting the bar ---- */
    sr_integration def;
    sr_integration_defaults(&def);
    printf("\n## The default method (%s) against the accuracy bar 1e-8 max(1, 1e-5/delta)\n\n", def.method->name);
    printf("| tau | max error | max error / bar | us/ray | steps/ray | max abs H |\n|---:|---:|---:|---:|---:|---:|\n");
    const double taus[] = {0.3, 0.25, 0.2, 0.15, 0.1, 0.07, 0.04};
    for (int k = 0; k < (int)(sizeof taus / sizeof taus[0]); k++) {
        sr_integration in = def;
        in.tau = taus[k];
        run_stats st = run_median(&in, &set, reps);
        printf("| %g%s | %.2e | %.3f | %.1f | %.0f | %.1e |\n", taus[k], taus[k] == def.tau ? " (default)" : "",
               st.max_error, st.max_over_bar, st.us_per_ray, st.steps_per_ray, st.h_max);
    }
    return 0;
}
