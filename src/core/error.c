/* error.c — errors as values: the helpers that fill sr_error (kind, field,
 * rule, bounds, message) where an error is raised, and the names of kinds
 * and statuses. The library never prints, exits or aborts; callers decide
 * what to show, and act on the kind, never on the message's text. */
#include <stdarg.h>
#include <stdio.h>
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

sr_status sr_fail(sr_error *err, sr_error_kind kind, const char *field, const char *fmt, ...)
{
    if (err) {
        start(err, kind, field);
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(err->message, sizeof err->message, fmt, ap);
        va_end(ap);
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

sr_status sr_fail_range(sr_error *err, const char *field, double min, double max, int min_exclusive,
                        const char *fmt, ...)
{
    if (err) {
        start(err, SR_ERR_RANGE, field);
        sr_error_bounds(err, min, max, min_exclusive);
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(err->message, sizeof err->message, fmt, ap);
        va_end(ap);
    }
    return SR_EINVAL;
}

sr_status sr_fail_rule(sr_error *err, sr_error_kind kind, const char *field, const char *rule, const char *fmt,
                       ...)
{
    if (err) {
        start(err, kind, field);
        snprintf(err->rule, sizeof err->rule, "%s", rule);
        size_t n = (size_t)snprintf(err->message, sizeof err->message, "%s", rule);
        if (n < sizeof err->message) {
            va_list ap;
            va_start(ap, fmt);
            vsnprintf(err->message + n, sizeof err->message - n, fmt, ap);
            va_end(ap);
        }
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
