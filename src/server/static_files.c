/* static_files.c — static files (static_files.h). A path is accepted only
 * if every segment is [A-Za-z0-9._-]+ not starting with '.', it resolves
 * (realpath) inside the web directory, and it is a regular file. Must not:
 * follow a path out of the directory or reveal why a file is refused.
 */
#define _GNU_SOURCE
#include "static_files.h"

#include <fcntl.h>
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#define MAX_DEPTH 8

static const struct {
    const char *ext, *type;
} types[] = {
    {".html", "text/html; charset=utf-8"}, {".htm", "text/html; charset=utf-8"},
    {".js", "text/javascript; charset=utf-8"}, {".mjs", "text/javascript; charset=utf-8"},
    {".css", "text/css; charset=utf-8"}, {".json", "application/json"}, {".map", "application/json"},
    {".svg", "image/svg+xml"}, {".png", "image/png"}, {".jpg", "image/jpeg"}, {".jpeg", "image/jpeg"},
    {".webp", "image/webp"}, {".ico", "image/x-icon"}, {".txt", "text/plain; charset=utf-8"},
    {".wasm", "application/wasm"}, {".woff2", "font/woff2"},
};

static const char *type_of(const char *path)
{
    const char *dot = strrchr(path, '.');
    for (size_t i = 0; dot && i < sizeof types / sizeof types[0]; i++)
        if (strcmp(dot, types[i].ext) == 0)
            return types[i].type;
    return "application/octet-stream";
}

static int plain_segments(const char *rel)
{
    int depth = 0;
    const char *s = rel;
    while (*s) {
        size_t n = strcspn(s, "/");
        if (n == 0 || s[0] == '.' || ++depth > MAX_DEPTH)
            return 0;
        for (size_t i = 0; i < n; i++) {
            char c = s[i];
            int ok = (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '.' ||
                     c == '_' || c == '-';
            if (!ok)
                return 0;
        }
        s += n;
        if (*s == '/') {
            s++;
            if (*s == '\0')
                return 0; /* "dir/" */
        }
    }
    return depth > 0;
}

static int not_found(const char *url_path, srv_problem *pb)
{
    return problem_set(pb, PB_NOT_FOUND, "", "no file at %.200s", url_path);
}

int static_open(const char *web_dir, const char *url_path, int *fd, size_t *size, const char **type,
                srv_problem *pb)
{
    *fd = -1;
    const char *rel = strcmp(url_path, "/") == 0 ? "index.html" : url_path + 1;
    char root[PATH_MAX], path[PATH_MAX], real[PATH_MAX];
    if (!web_dir[0] || url_path[0] != '/' || !plain_segments(rel) || !realpath(web_dir, root))
        return not_found(url_path, pb);
    int n = snprintf(path, sizeof path, "%s/%s", root, rel);
    if (n < 0 || (size_t)n >= sizeof path || !realpath(path, real))
        return not_found(url_path, pb);
    size_t rn = strlen(root);
    if (strncmp(real, root, rn) != 0 || real[rn] != '/')
        return not_found(url_path, pb); /* a symlink pointing out */
    int f = open(real, O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
    struct stat st;
    if (f < 0 || fstat(f, &st) != 0 || !S_ISREG(st.st_mode)) {
        if (f >= 0)
            close(f);
        return not_found(url_path, pb);
    }
    *fd = f;
    *size = (size_t)st.st_size;
    *type = type_of(real);
    return 0;
}
