/* error.c — errors as values: the helpers that fill sr_error (kind, field,
 * rule, bounds, what was got) where an error is raised, the one place its
 * message is made from that data (compose: the rule or the bounds in words,
 * "(got ...)", a full stop), and the names of kinds and statuses. The library never prints, exits or aborts; callers decide
 * what to show, and act on the kind, never on the message's text. */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "symray.h"

sr_status sr_error_status(sr_error_kind kind)
{
    switch (kind) {
    case SR_ERR_NONE: return SR_OK;
    case SR_ERR_MEMORY: return SR_ENOMEM;
    case SR_ERR_IO: return SR_EIO;
    case SR_ERR_CANCELLED: return SR_ECANCELLED;
    default: return SR_EINVAL;
    }
}

static void start(sr_error *err, sr_error_kind kind, const char *field)
{
    memset(err, 0, sizeof *err);
    err->kind = kind;
    snprintf(err->field, sizeof err->field, "%s", field ? field : "");
}

/* THE place an error's message is made from its data: what must hold (the
 * rule, or the bounds in words), then what was got, then a full stop:
 * "observer.r must be greater than rg = 1 (got 0.5)." */
static void compose(sr_error *err, const char *must, const char *got)
{
    size_t n = (size_t)snprintf(err->message, sizeof err->message, "%s", must);
    if (got[0] && n < sizeof err->message)
        n += (size_t)snprintf(err->message + n, sizeof err->message - n, " (got %s)", got);
    if (n > 0 && n + 1 < sizeof err->message && !strchr(".!?", err->message[n - 1]))
        snprintf(err->message + n, sizeof err->message - n, ".");
}

sr_status sr_fail(sr_error *err, sr_error_kind kind, const char *field, const char *fmt, ...)
{
    if (err) {
        start(err, kind, field);
        char text[sizeof err->message];
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(text, sizeof text, fmt, ap);
        va_end(ap);
        compose(err, text, "");
    }
    return sr_error_status(kind);
}

void sr_error_bounds(sr_error *err, double min, double max, int min_exclusive)
{
    if (!err)
        return;
    err->has_bounds = 1;
    err->min = min;
    err->max = max;
    err->min_exclusive = min_exclusive != 0;
}

/* A bound as a sentence writes it: %g where that is the number (1e+12,
 * 179.9), else every digit it needs. */
static void bound_text(char *out, size_t cap, double v)
{
    snprintf(out, cap, "%g", v);
    if (strtod(out, NULL) != v)
        snprintf(out, cap, "%.17g", v);
}

/* "between 0 and 180", "greater than 0 and at most 179.9", "at least 1", "greater than 0". */
static void bounds_words(char *out, size_t cap, double min, double max, int min_exclusive)
{
    char lo[32], hi[32];
    bound_text(lo, sizeof lo, min);
    bound_text(hi, sizeof hi, max);
    if (isinf(max))
        snprintf(out, cap, "%s %s", min_exclusive ? "greater than" : "at least", lo);
    else if (min_exclusive)
        snprintf(out, cap, "greater than %s and at most %s", lo, hi);
    else
        snprintf(out, cap, "between %s and %s", lo, hi);
}

sr_status sr_fail_range(sr_error *err, const char *field, double min, double max, int min_exclusive,
                        const char *unit, const char *fmt, ...)
{
    if (err) {
        start(err, SR_ERR_RANGE, field);
        sr_error_bounds(err, min, max, min_exclusive);
        char bounds[96], must[sizeof err->message], got[96];
        bounds_words(bounds, sizeof bounds, min, max, min_exclusive);
        snprintf(must, sizeof must, "%s must be %s%s%s", err->field, bounds, unit && unit[0] ? " " : "",
                 unit ? unit : "");
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(got, sizeof got, fmt, ap);
        va_end(ap);
        compose(err, must, got);
    }
    return SR_EINVAL;
}

sr_status sr_fail_rule(sr_error *err, sr_error_kind kind, const char *field, const char *rule, const char *fmt,
                       ...)
{
    if (err) {
        start(err, kind, field);
        snprintf(err->rule, sizeof err->rule, "%s", rule);
        char got[128];
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(got, sizeof got, fmt, ap);
        va_end(ap);
        compose(err, rule, got);
    }
    return sr_error_status(kind);
}

const char *sr_error_kind_name(sr_error_kind kind)
{
    switch (kind) {
    case SR_ERR_NONE: return "none";
    case SR_ERR_SYNTAX: return "syntax";
    case SR_ERR_UNKNOWN_FIELD: return "unknown_field";
    case SR_ERR_TYPE: return "type";
    case SR_ERR_RANGE: return "range";
    case SR_ERR_RULE: return "rule";
    case SR_ERR_NOT_FOUND: return "not_found";
    case SR_ERR_LIMIT: return "limit";
    case SR_ERR_FORMAT: return "format";
    case SR_ERR_MEMORY: return "memory";
    case SR_ERR_IO: return "io";
    case SR_ERR_CANCELLED: return "cancelled";
    case SR_ERR_INTERNAL: return "internal";
    }
    return "unknown";
}

const char *sr_status_name(sr_status s)
{
    switch (s) {
    case SR_OK: return "ok";
    case SR_EINVAL: return "invalid";
    case SR_ENOMEM: return "out_of_memory";
    case SR_ECANCELLED: return "cancelled";
    case SR_EIO: return "io";
    }
    return "unknown";
}
