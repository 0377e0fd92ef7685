/* main.c — the `symray` command-line tool: parses argv, reads the scene, calls
 * the shared request path (symray_io.h) and writes the output. Thin on
 * purpose: no physics, rendering or scene rules live here. A command is one
 * row of `commands`, a report one row of `bench_reports`; an option is one
 * row of `options`, parsed by the option table's machinery (options.h).
 */
#include <errno.h>
#include <jansson.h>
#include <limits.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <time.h>
#include <unistd.h>

#include "bench.h"
#include "options.h"
#include "scene_input.h"
#include "server.h"
#include "symray_io.h"

/* "symray: <field>: <message>" on stderr; returns the exit code. */
static int report(sr_status st, const sr_error *err) { return cli_report("symray", st, err); }

/* ------------------------------------------------------------ the options */

/* Which commands take an option. */
enum {
    FOR_RENDER = 1u << 0,
    FOR_TRACE = 1u << 1,
    FOR_INTEGRATORS = 1u << 2,
    FOR_LADDER = 1u << 3,
    FOR_ANIMATE = 1u << 5,
    FOR_BENCH_ALL = 1u << 4
};
#define FOR_SCENE (FOR_RENDER | FOR_TRACE | FOR_LADDER | FOR_ANIMATE)
#define FOR_IMAGES (FOR_RENDER | FOR_LADDER | FOR_ANIMATE)
#define FOR_ALL (FOR_RENDER | FOR_TRACE | FOR_INTEGRATORS | FOR_LADDER | FOR_ANIMATE | FOR_BENCH_ALL)

/* The ladder's default: rungs 0-5 show orders 0-5. */
#define LADDER_DEFAULT_RUNGS 6
/* Tables one ladder run keeps (one per observer: one table serves every rung). */
#define LADDER_TABLE_BYTES (16u << 20)

/* Everything one command line asked for. */
typedef struct {
    const char *scene_path;      /* NULL: defaults only; "-": stdin */
    cli_assignment *assignments; /* --set and aliases, command-line order */
    size_t n_assignments;
    const char *output_path; /* render: "-" is stdout; ladder: a directory */
    const char *sky_dir;
    const char *frames_dir; /* animate: where the frames go as PNGs, or NULL */
    int threads;
    int quiet;
    int pixel_given, pixel_i, pixel_j;
    int max_states;
    int rungs;
    int json;
    int quick;
    int help;
} cli_args;

/* --set PATH=VALUE: one scene assignment. */
static sr_status apply_assignment(void *target, const cli_option *opt, const char *value, sr_error *err)
{
    cli_args *a = target;
    return cli_assignment_parse(value, &a->assignments[a->n_assignments++], err);
}

/* An alias: VALUE for the scene field opt->data. */
static sr_status apply_alias(void *target, const cli_option *opt, const char *value, sr_error *err)
{
    cli_args *a = target;
    cli_assignment *as = &a->assignments[a->n_assignments++];
    snprintf(as->path, sizeof as->path, "%s", opt->data);
    as->value = value;
    return SR_OK;
}

/* --pixel I,J */
static sr_status apply_pixel(void *target, const cli_option *opt, const char *text, sr_error *err)
{
    cli_args *a = target;
    char *end_i, *end_j = NULL;
    long i = strtol(text, &end_i, 10), j = 0;
    int ok = end_i != text && *end_i == ',';
    if (ok) {
        j = strtol(end_i + 1, &end_j, 10);
        ok = end_j != end_i + 1 && *end_j == '\0';
    }
    if (!ok)
        return sr_fail(err, SR_ERR_TYPE, opt->name, "expected I,J, e.g. %s 320,180 (got \"%.40s\")",
                            opt->name, text);
    if (i < INT_MIN || i > INT_MAX || j < INT_MIN || j > INT_MAX)
        return sr_fail(err, SR_ERR_RANGE, opt->name, "pixel coordinates out of range (got \"%.40s\")",
                            text);
    a->pixel_given = 1;
    a->pixel_i = (int)i;
    a->pixel_j = (int)j;
    return SR_OK;
}

#define ARG(field) .offset = offsetof(cli_args, field)
#define ALIAS(path) .kind = CLI_OPT_CALL, .apply = apply_alias, .data = path

static const cli_option options[] = {
    {.name = "--out", .short_name = "-o", .metavar = "PATH", .commands = FOR_IMAGES, .kind = CLI_OPT_TEXT,
     ARG(output_path),
     .help = "render: write the PNG here (\"-\": standard output); ladder: the frames' directory; "
             "animate: the WebP film"},
    {.name = "--set", .metavar = "PATH=VALUE", .commands = FOR_SCENE, .kind = CLI_OPT_CALL,
     .apply = apply_assignment, .help = "set any scene field, e.g. --set camera.fov=30 (repeatable)"},
    {.name = "--method", .metavar = "NAME", .commands = FOR_SCENE, ALIAS("integrator.method"),
     .help = "= --set integrator.method=NAME"},
    {.name = "--frame", .metavar = "FRAME", .commands = FOR_SCENE, ALIAS("integrator.frame"),
     .help = "= --set integrator.frame=FRAME"},
    {.name = "--tau", .metavar = "T", .commands = FOR_SCENE, ALIAS("integrator.tau"),
     .help = "= --set integrator.tau=T"},
    {.name = "--width", .metavar = "W", .commands = FOR_SCENE, ALIAS("camera.width"),
     .help = "= --set camera.width=W"},
    {.name = "--height", .metavar = "H", .commands = FOR_SCENE, ALIAS("camera.height"),
     .help = "= --set camera.height=H"},
    {.name = "--mode", .metavar = "MODE", .commands = FOR_SCENE, ALIAS("mode"),
     .help = "= --set mode=MODE (table | direct)"},
    {.name = "--output", .metavar = "KIND", .commands = FOR_RENDER, ALIAS("output"),
     .help = "= --set output=KIND (image | order | steps | hamiltonian | error | status); the file is -o"},
    {.name = "--sky-dir", .metavar = "DIR", .commands = FOR_IMAGES, .kind = CLI_OPT_TEXT, ARG(sky_dir),
     .help = "where sky.kind image finds <sky.image>.png"},
    {.name = "--threads", .metavar = "N", .commands = FOR_IMAGES, .kind = CLI_OPT_INT, ARG(threads),
     .range = CLI_CLOSED(0, 4096),
     .help = "render threads (0: the OpenMP default; the image is the same for any N)"},
    {.name = "--quiet", .short_name = "-q", .commands = FOR_IMAGES, .kind = CLI_OPT_SWITCH, ARG(quiet),
     .help = "no progress bar and no summary line"},
    {.name = "--rungs", .metavar = "N", .commands = FOR_LADDER, .kind = CLI_OPT_INT, ARG(rungs),
     .range = CLI_CLOSED(1, SR_LADDER_MAX_RUNG + 1), .help = "write rungs 0 .. N-1 (default 6: orders 0-5)"},
    {.name = "--pixel", .metavar = "I,J", .commands = FOR_TRACE, .kind = CLI_OPT_CALL, .apply = apply_pixel,
     .help = "the pixel to trace (i = 0 left, j = 0 top; required)"},
    {.name = "--states", .metavar = "N", .commands = FOR_TRACE, .kind = CLI_OPT_INT, ARG(max_states),
     .range = CLI_CLOSED(0, INT_MAX),
     .help = "record at most N states, evenly spread, both ends included (default 0)"},
    {.name = "--frames-dir", .metavar = "DIR", .commands = FOR_ANIMATE, .kind = CLI_OPT_TEXT, ARG(frames_dir),
     .help = "also write each frame as DIR/frame-K.png (its still scene in the symray:scene chunk)"},
    {.name = "--json", .commands = FOR_INTEGRATORS, .kind = CLI_OPT_SWITCH, ARG(json),
     .help = "print the registry as JSON"},
    {.name = "--quick", .commands = FOR_BENCH_ALL, .kind = CLI_OPT_SWITCH, ARG(quick),
     .help = "run each report in its --quick form"},
    CLI_OPTION_HELP(cli_args, help, FOR_ALL),
};
#undef ARG
#undef ALIAS

/* SCENE: the one positional argument of the scene commands. */
static sr_status take_scene(void *target, const char *arg, sr_error *err)
{
    cli_args *a = target;
    if (a->scene_path)
        return sr_fail(err, SR_ERR_RULE, "", "only one SCENE may be given (got \"%.80s\" and \"%.80s\")",
                            a->scene_path, arg);
    a->scene_path = arg;
    return SR_OK;
}

static cli_parser parser_for(const char *command, unsigned command_bit)
{
    return (cli_parser){.command = command, CLI_ROWS(options), .bit = command_bit,
                        .operand = (command_bit & FOR_SCENE) ? take_scene : NULL};
}

/* Parses the arguments after the command name. Options and the one
 * positional SCENE may come in any order; "--" ends the options. */
static sr_status parse_args(const char *command, unsigned command_bit, int argc, char **argv,
                            cli_args *a, sr_error *err)
{
    memset(a, 0, sizeof *a);
    a->rungs = LADDER_DEFAULT_RUNGS;
    a->assignments = calloc((size_t)argc + 1, sizeof *a->assignments);
    if (!a->assignments)
        return sr_fail(err, SR_ERR_MEMORY, "", "out of memory");
    const cli_parser p = parser_for(command, command_bit);
    return cli_options_parse(&p, argc, argv, a, err);
}

static void free_args(cli_args *a) { free(a->assignments); }

/* ------------------------------------------------------------------- help */

typedef struct cli_command cli_command;
struct cli_command {
    const char *name;
    int (*run)(const cli_command *cmd, int argc, char **argv);
    unsigned bit;        /* FOR_* */
    const char *usage;   /* after "usage: " */
    const char *summary; /* one line for `symray --help` */
    const char *details; /* paragraphs for `symray COMMAND --help` */
};

static void print_options(FILE *out, const char *command, unsigned command_bit)
{
    const cli_parser p = parser_for(command, command_bit);
    cli_options_print(out, &p);
}

/* The rule a field's value must follow, from its parameter-table row. An
 * ENUM row without choices takes them from the integrator registry. */
static void param_rule(const sr_param *p, char *rule, size_t cap)
{
    rule[0] = '\0';
    if (p->type == SR_PARAM_ENUM && !p->choices) {
        snprintf(rule, cap, "a name from `symray integrators`");
    } else if (p->type == SR_PARAM_ENUM) {
        size_t used = 0;
        for (const char *const *c = p->choices; *c && used < cap; c++)
            used += (size_t)snprintf(rule + used, cap - used, "%s%s", c == p->choices ? "" : " | ", *c);
    } else if (p->type == SR_PARAM_NUMBER || p->type == SR_PARAM_INT) {
        snprintf(rule, cap, "%s%g, %g]%s%s", p->min_exclusive ? "(" : "[", p->min, p->max,
                 p->unit && p->unit[0] ? " " : "", p->unit ? p->unit : "");
    } else if (p->type == SR_PARAM_VEC3) {
        snprintf(rule, cap, "x,y,z");
    } else if (p->type == SR_PARAM_BOOL) {
        snprintf(rule, cap, "true | false");
    } else {
        snprintf(rule, cap, "text");
    }
    if (p->nullable) {
        size_t used = strlen(rule);
        snprintf(rule + used, cap - used, ", or null");
    }
}

/* The scene fields, read from the io layer's one parameter table. */
static void print_scene_fields(FILE *out)
{
    fprintf(out, "\nscene fields (JSON paths, and --set PATH=VALUE):\n");
    int path_width = 0;
    for (size_t k = 0; k < sr_param_count(); k++) {
        int n = (int)strlen(sr_param_at(k)->path);
        if (n > path_width)
            path_width = n;
    }
    for (size_t k = 0; k < sr_param_count(); k++) {
        const sr_param *p = sr_param_at(k);
        char rule[256], def[128];
        param_rule(p, rule, sizeof rule);
        sr_param_default_text(p, def, sizeof def);
        fprintf(out, "  %-*s  %s; default %s\n", path_width, p->path, rule, def[0] ? def : "\"\"");
        if (p->help && p->help[0])
            fprintf(out, "  %-*s    %s\n", path_width, "", p->help);
    }
}

static void print_command_help(FILE *out, const cli_command *cmd)
{
    fprintf(out, "usage: %s\n\n%s\n", cmd->usage, cmd->details);
    if (cmd->bit)
        print_options(out, cmd->name, cmd->bit);
    if (cmd->bit & FOR_SCENE)
        print_scene_fields(out);
}

/* --------------------------------------------------------------- render */

#define PROGRESS_BAR_WIDTH 40

typedef struct {
    int last_percent; /* redraw only when this grows: at most 101 redraws */
    int drawn;
} progress_bar;

static int draw_progress(void *ctx, double fraction)
{
    progress_bar *bar = ctx;
    int percent = fraction >= 1.0 ? 100 : fraction > 0.0 ? (int)(fraction * 100.0) : 0;
    if (percent <= bar->last_percent)
        return 0;
    bar->last_percent = percent;
    bar->drawn = 1;
    int filled = percent * PROGRESS_BAR_WIDTH / 100;
    static const char hashes[] = "########################################";
    fprintf(stderr, "\rrendering [%.*s%*s] %3d%%", filled, hashes, PROGRESS_BAR_WIDTH - filled, "",
            percent);
    return 0;
}

static void clear_progress(const progress_bar *bar)
{
    if (bar->drawn)
        fprintf(stderr, "\r%*s\r", PROGRESS_BAR_WIDTH + 20, "");
}

static double seconds_now(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/* Writes bytes to path ("-": stdout); removes a partial file on failure. */
static sr_status write_output(const char *path, const sr_bytes *bytes, sr_error *err)
{
    int to_stdout = strcmp(path, "-") == 0;
    if (to_stdout && isatty(STDOUT_FILENO))
        return sr_fail(err, SR_ERR_RULE, "-o", "refusing to write a PNG to a terminal");
    FILE *out = to_stdout ? stdout : fopen(path, "wb");
    if (!out)
        return sr_fail(err, SR_ERR_IO, "", "cannot write %s: %s", path, strerror(errno));
    int ok = fwrite(bytes->data, 1, bytes->len, out) == bytes->len;
    ok = (to_stdout ? fflush(out) : fclose(out)) == 0 && ok;
    if (!ok) {
        int saved = errno;
        if (!to_stdout)
            remove(path);
        return sr_fail(err, SR_ERR_IO, "", "cannot write %s: %s", path, strerror(saved));
    }
    return SR_OK;
}

/* "mode table (137 nodes, error 8.7e-10, cached)" or "mode direct (why)". */
static void describe_mode(const sr_render_stats *stats, char *out, size_t cap)
{
    if (stats->mode == SR_MODE_DIRECT)
        snprintf(out, cap, "mode direct%s%s%s", stats->mode_reason ? " (" : "",
                 stats->mode_reason ? stats->mode_reason : "", stats->mode_reason ? ")" : "");
    else if (stats->table_nodes == 0)
        snprintf(out, cap, "mode table (no table needed)");
    else if (isfinite(stats->disk_error))
        snprintf(out, cap, "mode table (%ld nodes, error %.2g, disk error %.2g, %s)", stats->table_nodes,
                 stats->table_error, stats->disk_error, stats->table_cached ? "cached" : "built");
    else
        snprintf(out, cap, "mode table (%ld nodes, error %.2g, %s)", stats->table_nodes, stats->table_error,
                 stats->table_cached ? "cached" : "built");
}

static int run_render(const cli_command *cmd, int argc, char **argv)
{
    sr_error err = {0};
    cli_args a;
    sr_scene scene;
    sr_sky *sky = NULL;
    sr_bytes png = {0};
    sr_status st = parse_args(cmd->name, cmd->bit, argc, argv, &a, &err);
    if (st == SR_OK && a.help) {
        print_command_help(stdout, cmd);
        free_args(&a);
        return EXIT_SUCCESS;
    }
    if (st == SR_OK) /* first: a mistyped --output KIND is named as the scene field it sets */
        st = cli_scene_assemble(a.scene_path, a.assignments, a.n_assignments, &scene, &err);
    if (st == SR_OK && !a.output_path)
        st = sr_fail(&err, SR_ERR_RULE, "-o", "render needs -o OUT.png (--output sets the output kind)");
    if (st == SR_OK)
        st = sr_sky_from_scene(&scene, a.sky_dir, &sky, &err);

    progress_bar bar = {.last_percent = -1};
    sr_render_control ctl = {.threads = a.threads};
    if (!a.quiet && isatty(STDERR_FILENO)) {
        ctl.progress = draw_progress;
        ctl.ctx = &bar;
    }
    sr_render_stats stats = {0};
    double started = seconds_now();
    if (st == SR_OK)
        st = sr_render_png(&scene, sky, &ctl, &png, &stats, &err);
    double seconds = seconds_now() - started;
    clear_progress(&bar);
    if (st == SR_OK)
        st = write_output(a.output_path, &png, &err);

    if (st == SR_OK && !a.quiet) {
        char mode[200];
        int out_w, out_h; /* the crop's size, or the whole image's */
        sr_scene_window(&scene, NULL, NULL, &out_w, &out_h);
        describe_mode(&stats, mode, sizeof mode);
        fprintf(stderr,
                "symray: %s: %dx%d in %.2f s; %ld rays, %ld steps; %ld escaped, %ld captured, "
                "%ld failed, %ld undecided, %ld max_steps; worst ray error %.2g rad; %s\n",
                a.output_path, out_w, out_h, seconds, stats.rays,
                stats.steps, stats.escaped, stats.captured, stats.failed, stats.undecided,
                stats.max_steps, stats.error_estimate, mode);
    }
    free(png.data);
    sr_sky_free(sky);
    free_args(&a);
    return st == SR_OK ? EXIT_SUCCESS : report(st, &err);
}

/* ---------------------------------------------------------------- trace */

static int run_trace(const cli_command *cmd, int argc, char **argv)
{
    sr_error err = {0};
    cli_args a;
    sr_scene scene;
    char *json = NULL;
    sr_status st = parse_args(cmd->name, cmd->bit, argc, argv, &a, &err);
    if (st == SR_OK && a.help) {
        print_command_help(stdout, cmd);
        free_args(&a);
        return EXIT_SUCCESS;
    }
    if (st == SR_OK && !a.pixel_given)
        st = sr_fail(&err, SR_ERR_RULE, "--pixel", "trace needs --pixel I,J");
    if (st == SR_OK)
        st = cli_scene_assemble(a.scene_path, a.assignments, a.n_assignments, &scene, &err);
    if (st == SR_OK)
        st = sr_trace_pixel_json(&scene, a.pixel_i, a.pixel_j, a.max_states, &json, &err);
    if (st == SR_OK && (printf("%s\n", json) < 0 || fflush(stdout) != 0))
        st = sr_fail(&err, SR_ERR_IO, "", "cannot write to standard output");
    free(json);
    free_args(&a);
    return st == SR_OK ? EXIT_SUCCESS : report(st, &err);
}

/* -------------------------------------------------------------- animate */

typedef struct {
    const char *dir; /* NULL: no frames written */
    size_t dir_len;
    sr_error *err;
} frames_out;

/* Writes frame k as DIR/frame-K.png with its still scene in the chunk. */
static int write_frame(void *ctx, int k, const sr_scene *frame, const uint8_t *rgb, int width, int height)
{
    frames_out *fo = ctx;
    if (!fo->dir)
        return 0;
    char path[PATH_MAX], *json = sr_scene_to_json(frame);
    sr_bytes png = {0};
    snprintf(path, sizeof path, "%.*s/frame-%03d.png", (int)fo->dir_len, fo->dir, k);
    sr_status st = json ? sr_png_encode_rgb8(rgb, width, height, json, &png, fo->err)
                        : sr_fail(fo->err, SR_ERR_MEMORY, "", "out of memory");
    if (st == SR_OK)
        st = write_output(path, &png, fo->err);
    free(json);
    free(png.data);
    return st != SR_OK;
}

static int run_animate(const cli_command *cmd, int argc, char **argv)
{
    sr_error err = {0}, frame_err = {0};
    cli_args a;
    sr_scene film;
    sr_sky *sky = NULL;
    sr_bytes webp = {0};
    sr_status st = parse_args(cmd->name, cmd->bit, argc, argv, &a, &err);
    if (st == SR_OK && a.help) {
        print_command_help(stdout, cmd);
        free_args(&a);
        return EXIT_SUCCESS;
    }
    if (st == SR_OK)
        st = cli_scene_assemble(a.scene_path, a.assignments, a.n_assignments, &film, &err);
    if (st == SR_OK && !a.output_path)
        st = sr_fail(&err, SR_ERR_RULE, "-o", "animate needs -o FILM.webp");
    if (st == SR_OK)
        st = sr_sky_from_scene(&film, a.sky_dir, &sky, &err);
    frames_out fo = {a.frames_dir, a.frames_dir ? strlen(a.frames_dir) : 0, &frame_err};
    while (fo.dir_len > 1 && fo.dir[fo.dir_len - 1] == '/')
        fo.dir_len--;
    if (st == SR_OK && fo.dir && mkdir(fo.dir, 0777) != 0 && errno != EEXIST)
        st = sr_fail(&err, SR_ERR_IO, "", "cannot create %s: %s", fo.dir, strerror(errno));

    progress_bar bar = {.last_percent = -1};
    sr_render_control ctl = {.threads = a.threads};
    if (!a.quiet && isatty(STDERR_FILENO)) {
        ctl.progress = draw_progress;
        ctl.ctx = &bar;
    }
    sr_render_stats stats = {0};
    double started = seconds_now();
    if (st == SR_OK)
        st = sr_render_film(&film, sky, &ctl, write_frame, &fo, &webp, &stats, &err);
    if (st == SR_ECANCELLED && frame_err.kind != SR_ERR_NONE) { /* a frame file failed: say which */
        err = frame_err;
        st = SR_EIO;
    }
    double seconds = seconds_now() - started;
    clear_progress(&bar);
    if (st == SR_OK)
        st = write_output(a.output_path, &webp, &err);
    if (st == SR_OK && !a.quiet) {
        int w, h;
        sr_scene_window(&film, NULL, NULL, &w, &h);
        fprintf(stderr, "symray: %s: %d frames of %dx%d at %d fps, %zu bytes, in %.2f s; %ld rays, %ld steps\n",
                a.output_path, film.animation.frames, w, h, film.animation.fps, webp.len, seconds, stats.rays,
                stats.steps);
    }
    free(webp.data);
    sr_sky_free(sky);
    free_args(&a);
    return st == SR_OK ? EXIT_SUCCESS : report(st, &err);
}

/* --------------------------------------------------------------- ladder */

/* Renders one rung scene with the shared cache and writes it to path. */
static sr_status write_rung(const sr_scene *scene, const sr_sky *sky, const sr_render_control *ctl,
                            const char *path, sr_render_stats *stats, sr_error *err)
{
    sr_bytes png = {0};
    sr_status st = sr_render_png(scene, sky, ctl, &png, stats, err);
    if (st == SR_OK)
        st = write_output(path, &png, err);
    free(png.data);
    return st;
}

static int run_ladder(const cli_command *cmd, int argc, char **argv)
{
    sr_error err = {0};
    cli_args a;
    sr_scene base;
    sr_sky *sky = NULL;
    sr_table_cache *tables = NULL;
    sr_status st = parse_args(cmd->name, cmd->bit, argc, argv, &a, &err);
    if (st == SR_OK && a.help) {
        print_command_help(stdout, cmd);
        free_args(&a);
        return EXIT_SUCCESS;
    }
    if (st == SR_OK && (!a.output_path || strcmp(a.output_path, "-") == 0))
        st = sr_fail(&err, SR_ERR_RULE, "-o", "ladder needs -o DIR, a directory for the frames");
    if (st == SR_OK)
        st = cli_scene_assemble(a.scene_path, a.assignments, a.n_assignments, &base, &err);
    if (st == SR_OK)
        st = sr_sky_from_scene(&base, a.sky_dir, &sky, &err);
    if (st == SR_OK && !(tables = sr_table_cache_new(LADDER_TABLE_BYTES)))
        st = sr_fail(&err, SR_ERR_MEMORY, "", "out of memory");
    if (st == SR_OK && mkdir(a.output_path, 0777) != 0 && errno != EEXIST)
        st = sr_fail(&err, SR_ERR_IO, "", "cannot create %s: %s", a.output_path, strerror(errno));

    sr_render_control ctl = {.threads = a.threads, .tables = tables};
    for (int k = 0; st == SR_OK && k < a.rungs; k++) {
        sr_scene rung_scene;
        sr_ladder_rung rung;
        st = sr_ladder_scene(&base, k, &rung_scene, &rung, &err);
        char image_path[PATH_MAX], order_path[PATH_MAX];
        size_t dir_len = strlen(a.output_path); /* "ladder/" and "ladder" name the same directory */
        while (dir_len > 1 && a.output_path[dir_len - 1] == '/')
            dir_len--;
        snprintf(image_path, sizeof image_path, "%.*s/rung-%d.png", (int)dir_len, a.output_path, k);
        snprintf(order_path, sizeof order_path, "%.*s/rung-%d-order.png", (int)dir_len, a.output_path, k);
        sr_render_stats stats = {0}, order_stats = {0}; /* the image's tell whether the table was built */
        double started = seconds_now();
        rung_scene.output = SR_OUTPUT_IMAGE;
        if (st == SR_OK)
            st = write_rung(&rung_scene, sky, &ctl, image_path, &stats, &err);
        rung_scene.output = SR_OUTPUT_ORDER;
        if (st == SR_OK)
            st = write_rung(&rung_scene, sky, &ctl, order_path, &order_stats, &err);
        if (st == SR_OK && !a.quiet) {
            char mode[200];
            describe_mode(&stats, mode, sizeof mode);
            fprintf(stderr,
                    "symray: rung %d: fov %.3g deg, aim %.3g rad outside the shadow edge, centre order "
                    "%.2f; %.2f s; %s -> %s, %s\n",
                    k, rung.fov, rung.epsilon, rung.centre_order, seconds_now() - started, mode, image_path,
                    order_path);
        }
    }
    sr_table_cache_free(tables);
    sr_sky_free(sky);
    free_args(&a);
    return st == SR_OK ? EXIT_SUCCESS : report(st, &err);
}

/* ---------------------------------------------------------- integrators */

static const char *method_kind(const sr_method *m)
{
    if (m->flags & SR_METHOD_CLOSED_FORM)
        return "closed-form";
    if (m->flags & SR_METHOD_IMPLICIT)
        return "implicit";
    return (m->flags & SR_METHOD_EXPLICIT) ? "explicit" : "-";
}

static const char *yes_no(unsigned flags, unsigned bit) { return (flags & bit) ? "yes" : "no"; }

static void method_frames(const sr_method *m, char *out, size_t cap)
{
    const sr_frame frames[] = {SR_FRAME_PLANAR, SR_FRAME_GLOBAL};
    size_t used = 0;
    out[0] = '\0';
    for (size_t k = 0; k < sizeof frames / sizeof frames[0] && used < cap; k++)
        if (m->frames & (1u << frames[k]))
            used += (size_t)snprintf(out + used, cap - used, "%s%s", used ? "," : "",
                                     sr_frame_name(frames[k]));
}

static int print_methods_table(void)
{
    static const char *const header[] = {"NAME", "ORDER", "TAU", "TYPE", "SYMPLECTIC", "ADAPTIVE", "FRAMES"};
    int name_width = (int)strlen(header[0]);
    for (size_t k = 0; k < sr_method_count(); k++) {
        int n = (int)strlen(sr_method_at(k)->name);
        if (n > name_width)
            name_width = n;
    }
    printf("%-*s  %-5s  %-4s  %-11s  %-10s  %-8s  %-13s  %s\n", name_width, header[0], header[1], header[2],
           header[3], header[4], header[5], header[6], "SUMMARY");
    for (size_t k = 0; k < sr_method_count(); k++) {
        const sr_method *m = sr_method_at(k);
        char frames[32], order[16];
        method_frames(m, frames, sizeof frames);
        if (m->order > 0)
            snprintf(order, sizeof order, "%d", m->order);
        else
            snprintf(order, sizeof order, "-");
        printf("%-*s  %-5s  %-4g  %-11s  %-10s  %-8s  %-13s  %s\n", name_width, m->name, order, m->tau_rg,
               method_kind(m), yes_no(m->flags, SR_METHOD_SYMPLECTIC),
               yes_no(m->flags, SR_METHOD_ADAPTIVE), frames, m->summary ? m->summary : "");
    }
    sr_integration defaults;
    sr_integration_defaults(&defaults);
    printf("\ndefault: %s, %s frame, %s step, tau %g rg\n"
           "TAU: each method's step in rg when integrator.tau is not given (it follows rg and the method)\n",
           defaults.method ? defaults.method->name : "-", sr_frame_name(defaults.frame),
           sr_step_policy_name(defaults.step), defaults.tau);
    return fflush(stdout) == 0 ? EXIT_SUCCESS : CLI_EXIT_RUNTIME;
}

static int print_methods_json(void)
{
    char *text = sr_integrators_to_json(); /* the bytes GET /v1/integrators answers */
    if (!text) {
        fprintf(stderr, "symray: out of memory\n");
        return CLI_EXIT_RUNTIME;
    }
    int written = printf("%s\n", text) >= 0 && fflush(stdout) == 0;
    free(text);
    return written ? EXIT_SUCCESS : CLI_EXIT_RUNTIME;
}

static int run_integrators(const cli_command *cmd, int argc, char **argv)
{
    sr_error err = {0};
    cli_args a;
    sr_status st = parse_args(cmd->name, cmd->bit, argc, argv, &a, &err);
    int json = a.json, help = a.help;
    free_args(&a);
    if (st != SR_OK)
        return report(st, &err);
    if (help) {
        print_command_help(stdout, cmd);
        return EXIT_SUCCESS;
    }
    return json ? print_methods_json() : print_methods_table();
}

/* The daemon parses its own settings (src/server). */
static int run_serve(const cli_command *cmd, int argc, char **argv)
{
    (void)cmd;
    return symray_serve_main(argc, argv);
}

/* The reports parse their options with the same table machinery
 * (options.h; their rows are in bench/). argv[0] is the report's name. */
static int run_precision_report(const cli_command *cmd, int argc, char **argv)
{
    (void)cmd;
    return symray_bench_precision_main(argc, argv);
}

static int run_paper_report(const cli_command *cmd, int argc, char **argv)
{
    (void)cmd;
    return symray_bench_paper_main(argc, argv);
}

/* `symray bench all [--quick]`: every report into its docs/ folder, one
 * after the other (they are single-threaded and timed: running them side by
 * side would time each against the other). */
static int run_all_reports(const cli_command *cmd, int argc, char **argv)
{
    sr_error err = {0};
    cli_args a;
    sr_status st = parse_args("bench all", cmd->bit, argc - 1, argv + 1, &a, &err);
    int quick = a.quick, help = a.help;
    free_args(&a);
    if (st != SR_OK)
        return report(st, &err);
    if (help) {
        print_command_help(stdout, cmd);
        return EXIT_SUCCESS;
    }
    double started = seconds_now();
    char precision[] = "precision", paper[] = "paper", quick_flag[] = "--quick";
    char *pr_argv[] = {precision, quick ? quick_flag : NULL, NULL};
    char *pa_argv[] = {paper, quick ? quick_flag : NULL, NULL};
    int code = symray_bench_precision_main(1 + quick, pr_argv);
    if (code == 0)
        code = symray_bench_paper_main(1 + quick, pa_argv);
    fprintf(stderr, "symray: bench all: %s in %.0f s\n", code == 0 ? "done" : "failed", seconds_now() - started);
    return code;
}

/* `symray bench REPORT`: one row per report. */
static const cli_command bench_reports[] = {
    {.name = "precision", .run = run_precision_report},
    {.name = "paper", .run = run_paper_report},
    {.name = "all", .run = run_all_reports, .bit = FOR_BENCH_ALL, .usage = "symray bench all [--quick]",
     .details = "Runs bench precision, then bench paper, each into its docs/ folder (under 10\n"
                "minutes here). Exit codes: 0 done, 1 runtime failure, 2 bad usage."},
};

static int run_bench(const cli_command *cmd, int argc, char **argv)
{
    for (size_t k = 0; argc >= 1 && k < sizeof bench_reports / sizeof bench_reports[0]; k++)
        if (strcmp(argv[0], bench_reports[k].name) == 0)
            return bench_reports[k].run(&bench_reports[k], argc, argv);
    if (argc >= 1 && (strcmp(argv[0], "--help") == 0 || strcmp(argv[0], "-h") == 0)) {
        print_command_help(stdout, cmd);
        return EXIT_SUCCESS;
    }
    fprintf(stderr, "symray: bench: name a report: precision, paper or all (see symray bench --help)\n");
    return CLI_EXIT_USAGE;
}

/* ------------------------------------------------------------ commands */

static const cli_command commands[] = {
    {.name = "render", .run = run_render, .bit = FOR_RENDER,
     .usage = "symray render [SCENE.json | -] -o OUT.png [options]",
     .summary = "render a scene to a PNG",
     .details = "Renders the scene to a PNG whose tEXt chunk holds the canonical scene JSON.\n"
                "SCENE is a JSON file, \"-\" for standard input, or omitted for the defaults.\n"
                "The scene is built in this order: defaults, SCENE, then each --set and alias\n"
                "in command-line order; then it is validated. A progress bar is drawn when\n"
                "stderr is a terminal, and a one-line summary is printed at the end.\n"
                "Exit codes: 0 done, 1 runtime failure (I/O), 2 bad scene or usage."},
    {.name = "trace", .run = run_trace, .bit = FOR_TRACE,
     .usage = "symray trace [SCENE.json | -] --pixel I,J [--states N] [options]",
     .summary = "trace one pixel's ray and print its diagnostics as JSON",
     .details = "Answers the ray through the centre of pixel (I, J) and prints one JSON object:\n"
                "status, reason, sky {theta, phi, direction} (null unless escaped), swept (deg),\n"
                "order, method, frame, step, tau, direction (the camera's frame), static_direction\n"
                "(the static observer's: equal unless observer.motion moves the eye), doppler (D),\n"
                "b, delta, steps, evaluations, iterations, rejected, h_max, h_final, r_min,\n"
                "error_estimate (rad: against the closed form; a table's answer, its interval's),\n"
                "states [{step, s, r, angle, x, y, z, H}], mode,\n"
                "mode_reason, table_error, table_nodes, crossings [{psi, r, inside, g, order}]\n"
                "(every crossing of the disk's plane; null without a disk) and disk_hit (the\n"
                "crossing that coloured the pixel, or null). --mode table (the default) looks the\n"
                "pixel up in the observer's deflection table (steps 0) and reports the table's\n"
                "error estimate; --mode direct traces it. --states needs a traced ray, so it\n"
                "answers direct and says so in mode_reason.\n"
                "The scene is built as for render. Exit codes: 0, 1 (I/O), 2 (bad scene or usage)."},
    {.name = "ladder", .run = run_ladder, .bit = FOR_LADDER,
     .usage = "symray ladder [SCENE.json | -] -o DIR [--rungs N] [options]",
     .summary = "write the zoom ladder toward the shadow's edge, image and order map per rung",
     .details = "Writes DIR/rung-K.png and DIR/rung-K-order.png for K = 0 .. N-1 (the paper's Fig. 10):\n"
                "rung K aims just outside the shadow's edge, on the right of a camera looking at the\n"
                "hole, e^(pi K) closer to the edge than rung 0, so it is centred on light of order\n"
                "about K + 1/2: it swept (K + 1/2) pi about the hole (the same stars return every\n"
                "second rung). The scene's observer, sky, integrator, mode and image size are\n"
                "kept; its camera direction and fov are the rung's. One deflection table serves\n"
                "every rung.\n"
                "Exit codes: 0, 1 (I/O), 2 (bad scene or usage)."},
    {.name = "animate", .run = run_animate, .bit = FOR_ANIMATE,
     .usage = "symray animate [SCENE.json | -] -o FILM.webp [--frames-dir DIR] [options]",
     .summary = "render a film (animation.path orbit, infall, zoom or turn) to an animated WebP",
     .details = "Renders animation.frames frames of the scene's film and writes them as one\n"
                "looping animated WebP (lossy at animation.quality, or animation.lossless), shown\n"
                "at animation.fps. Each frame is a still scene (its animation fields the\n"
                "defaults); --frames-dir DIR also writes frame K as DIR/frame-K.png with that\n"
                "scene in its symray:scene chunk, so `symray render` of the chunk gives the same\n"
                "pixels. The scene is built as for render; a progress bar is drawn when stderr\n"
                "is a terminal. Exit codes: 0, 1 (I/O), 2 (bad scene or usage)."},
    {.name = "serve", .run = run_serve, .bit = 0, .usage = "symray serve [options]",
     .summary = "serve renders and traces over HTTP",
     .details = "Starts the render service; \"symray serve --help\" lists its settings."},
    {.name = "bench", .run = run_bench, .bit = 0, .usage = "symray bench precision|paper|all [options]",
     .summary = "run a report: speed against error (precision), the paper reproduced (paper), or both (all)",
     .details = "precision: every integrator, frame, step policy and tau on the fixed ray set,\n"
                "written to docs/precision/ (CSV, plots, the fastest configuration per target).\n"
                "paper: the paper's figures (H over 25,000 steps as in Fig. 2/3, and the rendered\n"
                "figures with per-method times), written to docs/paper/.\n"
                "all: precision, then paper, into their docs/ folders (under 10 minutes here).\n"
                "\"symray bench REPORT --help\" lists a report's options (--quick, --out DIR, ...)."},
    {.name = "integrators", .run = run_integrators, .bit = FOR_INTEGRATORS,
     .usage = "symray integrators [--json]",
     .summary = "list the integrator registry",
     .details = "Lists every integrator: name, order, type (explicit, implicit, closed-form),\n"
                "whether it is symplectic and adaptive, and the frames it supports."},
};
#define N_COMMANDS (sizeof commands / sizeof commands[0])

static void print_usage(FILE *out)
{
    fprintf(out, "usage: symray COMMAND [options]\n\n"
                 "Ray-traces light near a Schwarzschild black hole.\n\ncommands:\n");
    for (size_t k = 0; k < N_COMMANDS; k++)
        fprintf(out, "  %-13s %s\n", commands[k].name, commands[k].summary);
    fprintf(out, "\n\"symray COMMAND --help\" shows a command's options; \"symray --version\" the version.\n"
                 "Exit codes: 0 done, 1 runtime failure (I/O), 2 bad scene or usage.\n");
}

int main(int argc, char **argv)
{
    if (argc < 2) {
        print_usage(stderr);
        return CLI_EXIT_USAGE;
    }
    const char *name = argv[1];
    if (strcmp(name, "--help") == 0 || strcmp(name, "-h") == 0 || strcmp(name, "help") == 0) {
        print_usage(stdout);
        return EXIT_SUCCESS;
    }
    if (strcmp(name, "--version") == 0) {
        printf("symray %s\n", SYMRAY_VERSION);
        return EXIT_SUCCESS;
    }
    for (size_t k = 0; k < N_COMMANDS; k++)
        if (strcmp(name, commands[k].name) == 0)
            return commands[k].run(&commands[k], argc - 2, argv + 2);
    fprintf(stderr, "symray: unknown command \"%s\" (see symray --help)\n", name);
    return CLI_EXIT_USAGE;
}
