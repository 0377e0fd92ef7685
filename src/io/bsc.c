/* bsc.c — loads xplanet's copy of the Yale Bright Star Catalogue.
 *
 * Owns: the parse of stars/BSC into sr_star rows. Must not: print, or
 * allocate without bound on a file that is not the catalogue.
 *
 * The format (xplanet 1.3, Debian's /usr/share/xplanet/stars/BSC): lines
 * starting with '#' and blank lines are comments; every other line starts
 * with three numbers — declination (degrees), right ascension (HOURS, 0-24)
 * and visual magnitude — followed by a quoted name and catalogue numbers,
 * which xplanet ignores and so does this. 9095 stars, brightest first:
 *   -16.7161  6.7525 -1.46 "  9Alp CMa" 2491  48915 151881
 * Stored as theta = 90 deg - Dec, phi = 15 deg * RA (both radians).
 */
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "symray_io.h"

#define BSC_MAX_LINE 1024    /* characters; its lines are ~60 */

#define DEG_TO_RAD 0.017453292519943295

/* Parses "Dec RA Mag ..." into a star; 0 or -1 if the line is malformed. */
static int parse_line(const char *s, sr_star *out) {
    char *end;
    errno = 0;
    double dec = strtod(s, &end);
    if (end == s) return -1;
    s = end;
    double ra = strtod(s, &end);
    if (end == s) return -1;
    s = end;
    double mag = strtod(s, &end);
    if (end == s || errno == ERANGE) return -1;
    if (*end != '\0' && *end != ' ' && *end != '\t' && *end != '\n' && *end != '\r') return -1;
    if (!(dec >= -90.0 && dec <= 90.0) || !(ra >= 0.0 && ra <= 24.0) || !(mag >= -30.0 && mag <= 30.0))
        return -1;
    out->theta = (90.0 - dec) * DEG_TO_RAD;
    out->phi = ra * 15.0 * DEG_TO_RAD;
    if (out->phi >= 2.0 * 3.14159265358979323846) out->phi = 0.0; /* RA 24h is 0h */
    out->magnitude = (float)mag;
    return 0;
}

sr_status sr_bsc_load(const char *path, sr_star **stars, size_t *n, sr_error *err) {
    if (!stars || !n) return sr_fail(err, SR_ERR_INTERNAL, "sky.kind", "no output for the star catalogue");
    *stars = NULL;
    *n = 0;
    if (!path) path = SR_BSC_DEFAULT_PATH;
    FILE *f = fopen(path, "r");
    if (!f) {
        int e = errno;
        return sr_fail(err, SR_ERR_IO, "sky.kind", "cannot open star catalogue %s: %s (install Debian package xplanet)",
                            path, strerror(e));
    }
    sr_star *list = NULL;
    size_t count = 0, cap = 0;
    long line_no = 0;
    char line[BSC_MAX_LINE + 2]; /* the line, its newline and NUL */
    sr_status st = SR_OK;
    while (fgets(line, sizeof line, f)) {
        if (++line_no > SR_BSC_MAX_STARS) {
            st = sr_fail(err, SR_ERR_IO, "sky.kind", "%s has more than %d lines; it is not the star catalogue",
                              path, SR_BSC_MAX_STARS);
            goto fail;
        }
        size_t len = strlen(line);
        if (len > 0 && line[len - 1] != '\n' && !feof(f)) {
            st = sr_fail(err, SR_ERR_IO, "sky.kind", "%s:%ld: line longer than %d characters", path, line_no,
                              BSC_MAX_LINE);
            goto fail;
        }
        const char *s = line + strspn(line, " \t\r\n");
        if (*s == '\0' || *s == '#') continue;
        sr_star star;
        if (parse_line(s, &star) != 0) {
            st = sr_fail(err, SR_ERR_IO, "sky.kind", "%s:%ld: expected Dec (deg), RA (hours), magnitude", path,
                              line_no);
            goto fail;
        }
        if (count == cap) {
            size_t ncap = cap ? cap * 2 : 1024;
            sr_star *p = realloc(list, ncap * sizeof *p);
            if (!p) {
                st = sr_fail(err, SR_ERR_MEMORY, "sky.kind", "out of memory loading %s", path);
                goto fail;
            }
            list = p;
            cap = ncap;
        }
        list[count++] = star;
    }
    if (ferror(f)) {
        st = sr_fail(err, SR_ERR_IO, "sky.kind", "cannot read star catalogue %s", path);
        goto fail;
    }
    if (count == 0) {
        st = sr_fail(err, SR_ERR_IO, "sky.kind", "star catalogue %s holds no stars", path);
        goto fail;
    }
    fclose(f);
    *stars = list;
    *n = count;
    return SR_OK;
fail:
    fclose(f);
    free(list);
    return st;
}
