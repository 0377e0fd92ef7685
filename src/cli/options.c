/* options.c — the option table's mechanics (options.h): finding a row,
 * parsing its value into the caller's field, the help listing and the error
 * line. Knows no command and no option: those are the callers' rows.
 */
#include <math.h>
#include <stdlib.h>
#include <string.h>

#include "options.h"

/* Whether a row serves the parser's command. */
static int applies(const cli_parser *p, const cli_option *opt)
{
    return opt->commands == 0 || (opt->commands & p->bit) != 0;
}

/* Finds the row arg names: "--name", "--name=value" (*inline_value set) or "-o". */
static const cli_option *find_option(const cli_parser *p, const char *arg, const char **inline_value)
{
    *inline_value = NULL;
    for (size_t k = 0; k < p->n_rows; k++) {
        const cli_option *opt = &p->rows[k];
        size_t n = strlen(opt->name);
        if (strncmp(arg, opt->name, n) == 0 && (arg[n] == '\0' || arg[n] == '=')) {
            if (arg[n] == '=')
                *inline_value = arg + n + 1;
            return opt;
        }
        if (opt->short_name && strcmp(arg, opt->short_name) == 0)
            return opt;
    }
    return NULL;
}

/* "an integer in [0, 4096]", "a number in (-80, 80) degrees". */
static void range_rule(const cli_option *opt, char *out, size_t cap)
{
    const cli_range *r = &opt->range;
    const char *fmt = opt->kind == CLI_OPT_INT ? "%s%.0f, %.0f%s%s%s" : "%s%g, %g%s%s%s";
    int used = snprintf(out, cap, "%s", opt->kind == CLI_OPT_INT ? "an integer in " : "a number in ");
    if (used < 0 || (size_t)used >= cap)
        return;
    snprintf(out + used, cap - (size_t)used, fmt, r->min_open ? "(" : "[", r->min, r->max,
             r->max_open ? ")" : "]", r->unit ? " " : "", r->unit ? r->unit : "");
}

static int in_range(const cli_range *r, double v)
{
    return (r->min_open ? v > r->min : v >= r->min) && (r->max_open ? v < r->max : v <= r->max);
}

/* An integer (base 10) or a finite number, the whole word, within the row's range. */
static sr_status parse_number(const cli_option *opt, const char *text, double *out, sr_error *err)
{
    char *end;
    double v = opt->kind == CLI_OPT_INT ? (double)strtol(text, &end, 10) : strtod(text, &end);
    int is_number = end != text && *end == '\0' && isfinite(v);
    if (is_number && in_range(&opt->range, v)) {
        *out = v;
        return SR_OK;
    }
    char rule[96];
    range_rule(opt, rule, sizeof rule);
    if (!is_number)
        return sr_fail(err, SR_ERR_TYPE, opt->name, "expected %s (got \"%.40s\")", rule, text);
    /* the bounds as data (an open upper end is in the message only) */
    char expected[128];
    snprintf(expected, sizeof expected, "expected %s", rule);
    sr_fail_rule(err, SR_ERR_RANGE, opt->name, expected, "\"%.40s\"", text);
    sr_error_bounds(err, opt->range.min, opt->range.max, opt->range.min_open);
    return SR_EINVAL;
}

static sr_status apply_row(const cli_option *opt, const char *value, void *target, sr_error *err)
{
    char *field = (char *)target + opt->offset;
    double v;
    sr_status st;
    switch (opt->kind) {
    case CLI_OPT_SWITCH: *(int *)field = 1; return SR_OK;
    case CLI_OPT_TEXT: *(const char **)field = value; return SR_OK;
    case CLI_OPT_LIST: {
        int *count = (int *)((char *)target + opt->count_offset);
        if ((size_t)*count >= opt->cap)
            return sr_fail(err, SR_ERR_LIMIT, opt->name, "may be given at most %zu times", opt->cap);
        ((const char **)field)[(*count)++] = value;
        return SR_OK;
    }
    case CLI_OPT_INT:
        if ((st = parse_number(opt, value, &v, err)) == SR_OK)
            *(int *)field = (int)v;
        return st;
    case CLI_OPT_NUMBER:
        if ((st = parse_number(opt, value, &v, err)) == SR_OK)
            *(double *)field = v;
        return st;
    case CLI_OPT_CALL: return opt->apply(target, opt, value, err);
    }
    return sr_fail(err, SR_ERR_INTERNAL, opt->name, "unhandled option");
}

sr_status cli_options_parse(const cli_parser *p, int argc, char **argv, void *target, sr_error *err)
{
    int options_done = 0;
    for (int k = 0; k < argc; k++) {
        const char *arg = argv[k];
        int is_option = !options_done && arg[0] == '-' && arg[1] != '\0';
        if (is_option && strcmp(arg, "--") == 0) {
            options_done = 1;
            continue;
        }
        if (!is_option) {
            if (!p->operand)
                return sr_fail(err, SR_ERR_RULE, "", "%s takes no argument (got \"%.80s\")", p->command, arg);
            sr_status st = p->operand(target, arg, err);
            if (st != SR_OK)
                return st;
            continue;
        }
        const char *value;
        const cli_option *opt = find_option(p, arg, &value);
        if (!opt || !applies(p, opt))
            return sr_fail(err, SR_ERR_UNKNOWN_FIELD, "", "%s does not take %.80s (see symray %s --help)",
                           p->command, arg, p->command);
        if (opt->metavar && !value) {
            if (k + 1 >= argc)
                return sr_fail(err, SR_ERR_TYPE, opt->name, "needs a value (%s %s)", opt->name, opt->metavar);
            value = argv[++k];
        } else if (!opt->metavar && value) {
            return sr_fail(err, SR_ERR_TYPE, opt->name, "takes no value");
        }
        sr_status st = apply_row(opt, value, target, err);
        if (st != SR_OK)
            return st;
    }
    return SR_OK;
}

void cli_options_print(FILE *out, const cli_parser *p)
{
    fprintf(out, "\noptions:\n");
    for (size_t k = 0; k < p->n_rows; k++) {
        const cli_option *opt = &p->rows[k];
        if (!applies(p, opt))
            continue;
        char left[64];
        snprintf(left, sizeof left, "%s%s%s%s%s", opt->short_name ? opt->short_name : "",
                 opt->short_name ? ", " : "    ", opt->name, opt->metavar ? " " : "",
                 opt->metavar ? opt->metavar : "");
        fprintf(out, "  %-26s %s\n", left, opt->help);
    }
}

void cli_options_help(FILE *out, const cli_parser *p)
{
    fputs(p->usage ? p->usage : "", out);
    cli_options_print(out, p);
}

int cli_options_read(const cli_parser *p, int argc, char **argv, void *target, const int *help)
{
    sr_error err = {0};
    sr_status st = cli_options_parse(p, argc, argv, target, &err);
    if (st != SR_OK)
        return cli_report("symray", st, &err);
    if (*help) {
        cli_options_help(stdout, p);
        return fflush(stdout) == 0 ? EXIT_SUCCESS : CLI_EXIT_RUNTIME;
    }
    return CLI_CONTINUE;
}

int cli_report(const char *program, sr_status st, const sr_error *err)
{
    const char *message = err->message[0] ? err->message : sr_status_name(st);
    size_t n = strlen(err->field);
    if (n && strncmp(message, err->field, n) == 0 && message[n] == ' ')
        fprintf(stderr, "%s: %s\n", program, message); /* the message names its field already */
    else if (n)
        fprintf(stderr, "%s: %s: %s\n", program, err->field, message);
    else
        fprintf(stderr, "%s: %s\n", program, message);
    return st == SR_OK ? EXIT_SUCCESS : st == SR_EINVAL ? CLI_EXIT_USAGE : CLI_EXIT_RUNTIME;
}
