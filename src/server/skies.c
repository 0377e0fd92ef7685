/* skies.c — the sky store (skies.h). Files: DATA_DIR/skies/NAME.png, written
 * as .tmp-* then renamed; a rwlock keeps the table and the files consistent
 * (readers decode under the read lock, PUT and DELETE change both under the
 * write lock), a mutex guards the table itself. Must not: decode a PNG
 * before its size passed the limits, or leave a partial file under a name.
 */
#define _GNU_SOURCE
#include "skies.h"

#include <dirent.h>
#include <errno.h>
#include <fcntl.h>
#include <limits.h>
#include <pthread.h>
#include <stdatomic.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

#include "util.h"

#define TMP_PREFIX ".tmp-"
/* NAME.owner beside NAME.png holds the label of the credential that stored it. */
#define OWNER_SUFFIX ".owner"

struct srv_sky_ref {
    atomic_int refs;
    sr_sky *sky;
};

typedef struct {
    char name[64];
    char owner[40]; /* the label of the credential that stored it ("" for skies from before credentials) */
    uint64_t hash;
    long bytes;
    int width, height;
    srv_sky_ref *decoded; /* the table's reference, or NULL */
    unsigned long last_used;
} entry;

struct srv_skies {
    char dir[PATH_MAX]; /* DATA_DIR/skies, or "" */
    srv_sky_limits lim;
    pthread_rwlock_t files;
    pthread_mutex_t lock;
    entry *entries;
    size_t n, cap;
    srv_sky_ref *builtin[SR_SKY_KINDS]; /* by sr_sky_kind; bsc built on first use */
    unsigned long clock;
    atomic_uint tmp_counter;
    atomic_long decodes; /* stored skies decoded for renders (the cache's misses) */
};

static const uint8_t png_signature[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};

/* ------------------------------------------------------------ references */

static srv_sky_ref *ref_new(sr_sky *sky)
{
    srv_sky_ref *r = malloc(sizeof *r);
    if (!r) {
        sr_sky_free(sky);
        return NULL;
    }
    atomic_init(&r->refs, 1);
    r->sky = sky;
    return r;
}

static srv_sky_ref *ref_retain(srv_sky_ref *r)
{
    atomic_fetch_add(&r->refs, 1);
    return r;
}

void sky_ref_release(srv_sky_ref *r)
{
    if (!r || atomic_fetch_sub(&r->refs, 1) != 1)
        return;
    sr_sky_free(r->sky);
    free(r);
}

const sr_sky *sky_ref_sky(const srv_sky_ref *r) { return r->sky; }

/* A built-in sky through the shared request path (sr_sky_from_scene). */
static srv_sky_ref *build_builtin(sr_sky_kind kind, srv_problem *pb)
{
    sr_scene scene;
    sr_scene_defaults(&scene);
    scene.sky.kind = kind;
    sr_sky *sky = NULL;
    sr_error err = {0};
    sr_status st = sr_sky_from_scene(&scene, NULL, &sky, &err);
    if (st != SR_OK) {
        problem_from_sr(pb, st, &err);
        return NULL;
    }
    srv_sky_ref *r = ref_new(sky);
    if (!r)
        problem_set(pb, PB_OUT_OF_MEMORY, "sky.kind", "out of memory building a sky");
    return r;
}

/* ----------------------------------------------------------------- table */

static entry *find(srv_skies *s, const char *name)
{
    for (size_t i = 0; i < s->n; i++)
        if (strcmp(s->entries[i].name, name) == 0)
            return &s->entries[i];
    return NULL;
}

static entry *add(srv_skies *s, const char *name)
{
    if (s->n == s->cap) {
        size_t cap = s->cap ? s->cap * 2 : 16;
        entry *e = realloc(s->entries, cap * sizeof *e);
        if (!e)
            return NULL;
        s->entries = e;
        s->cap = cap;
    }
    entry *e = &s->entries[s->n++];
    memset(e, 0, sizeof *e);
    snprintf(e->name, sizeof e->name, "%s", name);
    return e;
}

static void drop(srv_skies *s, entry *e)
{
    sky_ref_release(e->decoded);
    *e = s->entries[--s->n];
}

/* Width and height from the IHDR chunk, which a valid PNG has first. */
static void png_dimensions(const uint8_t *d, size_t len, int *w, int *h)
{
    *w = *h = 0;
    if (len < 24 || memcmp(d, png_signature, 8) != 0 || memcmp(d + 12, "IHDR", 4) != 0)
        return;
    unsigned long W = (unsigned long)d[16] << 24 | (unsigned long)d[17] << 16 | (unsigned long)d[18] << 8 | d[19];
    unsigned long H = (unsigned long)d[20] << 24 | (unsigned long)d[21] << 16 | (unsigned long)d[22] << 8 | d[23];
    *w = W > INT_MAX ? INT_MAX : (int)W;
    *h = H > INT_MAX ? INT_MAX : (int)H;
}

static int read_all(const char *path, uint8_t **data, size_t *len)
{
    *data = NULL;
    *len = 0;
    int fd = open(path, O_RDONLY | O_CLOEXEC);
    if (fd < 0)
        return -1;
    struct stat st;
    if (fstat(fd, &st) != 0 || !S_ISREG(st.st_mode)) {
        close(fd);
        return -1;
    }
    uint8_t *buf = malloc(st.st_size > 0 ? (size_t)st.st_size : 1);
    size_t got = 0;
    while (buf && got < (size_t)st.st_size) {
        ssize_t n = read(fd, buf + got, (size_t)st.st_size - got);
        if (n < 0 && errno == EINTR)
            continue;
        if (n <= 0)
            break;
        got += (size_t)n;
    }
    close(fd);
    if (!buf || got != (size_t)st.st_size) {
        free(buf);
        return -1;
    }
    *data = buf;
    *len = got;
    return 0;
}

/* The owner sidecar's path. */
static void owner_path(const srv_skies *s, const char *name, char *out, size_t cap)
{
    snprintf(out, cap, "%s/%s" OWNER_SUFFIX, s->dir, name);
}

static void read_owner(const srv_skies *s, const char *name, char *owner, size_t cap)
{
    char path[PATH_MAX + 128];
    owner_path(s, name, path, sizeof path);
    owner[0] = '\0';
    FILE *f = fopen(path, "r");
    if (!f)
        return;
    if (fgets(owner, (int)cap, f))
        owner[strcspn(owner, "\r\n")] = '\0';
    fclose(f);
}

/* Hashes every NAME.png in the directory; removes stale temporary files. */
static int scan(srv_skies *s, srv_problem *pb)
{
    DIR *d = opendir(s->dir);
    if (!d)
        return problem_set(pb, PB_IO_ERROR, "", "cannot read %s: %s", s->dir,
                           strerror(errno));
    struct dirent *de;
    while ((de = readdir(d)) != NULL) {
        char path[PATH_MAX + 300];
        if (strncmp(de->d_name, TMP_PREFIX, strlen(TMP_PREFIX)) == 0) {
            snprintf(path, sizeof path, "%s/%s", s->dir, de->d_name);
            unlink(path); /* a crash mid-upload: never visible under a name */
            continue;
        }
        size_t n = strlen(de->d_name);
        if (n < 5 || n - 4 >= 64 || strcmp(de->d_name + n - 4, ".png") != 0)
            continue;
        char name[64];
        memcpy(name, de->d_name, n - 4);
        name[n - 4] = '\0';
        if (!srv_sky_name_ok(name))
            continue;
        snprintf(path, sizeof path, "%s/%s", s->dir, de->d_name);
        uint8_t *data;
        size_t len;
        if (read_all(path, &data, &len) != 0)
            continue;
        entry *e = add(s, name);
        if (e) {
            e->hash = srv_fnv1a(SRV_FNV_SEED, data, len);
            e->bytes = (long)len;
            png_dimensions(data, len, &e->width, &e->height);
            read_owner(s, name, e->owner, sizeof e->owner);
        }
        free(data);
    }
    closedir(d);
    return 0;
}

static int make_dir(const char *path)
{
    if (mkdir(path, 0755) == 0 || errno == EEXIST) {
        struct stat st;
        return stat(path, &st) == 0 && S_ISDIR(st.st_mode) ? 0 : -1;
    }
    return -1;
}

srv_skies *skies_open(const char *data_dir, const srv_sky_limits *lim, srv_problem *pb)
{
    srv_skies *s = calloc(1, sizeof *s);
    if (!s) {
        problem_set(pb, PB_OUT_OF_MEMORY, "", "out of memory");
        return NULL;
    }
    s->lim = *lim;
    pthread_rwlock_init(&s->files, NULL);
    pthread_mutex_init(&s->lock, NULL);
    static const sr_sky_kind eager[] = {SR_SKY_STARS, SR_SKY_FOUR_COLOR, SR_SKY_GRID};
    for (size_t i = 0; i < sizeof eager / sizeof eager[0]; i++)
        if (!(s->builtin[eager[i]] = build_builtin(eager[i], pb))) {
            skies_close(s);
            return NULL;
        }
    if (data_dir && data_dir[0]) {
        int n = snprintf(s->dir, sizeof s->dir, "%s/skies", data_dir);
        if (n < 0 || (size_t)n >= sizeof s->dir - 80) {
            problem_set(pb, PB_IO_ERROR, "", "--data-dir is too long");
            skies_close(s);
            return NULL;
        }
        if (make_dir(data_dir) != 0 || make_dir(s->dir) != 0) {
            problem_set(pb, PB_IO_ERROR, "", "cannot create %s: %s", s->dir,
                        strerror(errno));
            skies_close(s);
            return NULL;
        }
        if (scan(s, pb) != 0) {
            skies_close(s);
            return NULL;
        }
    }
    return s;
}

void skies_close(srv_skies *s)
{
    if (!s)
        return;
    while (s->n)
        drop(s, &s->entries[s->n - 1]);
    free(s->entries);
    for (size_t k = 0; k < sizeof s->builtin / sizeof s->builtin[0]; k++)
        sky_ref_release(s->builtin[k]);
    pthread_rwlock_destroy(&s->files);
    pthread_mutex_destroy(&s->lock);
    free(s);
}

int skies_enabled(const srv_skies *s) { return s->dir[0] != '\0'; }
const char *skies_dir(const srv_skies *s) { return s->dir; }

static int not_stored(srv_skies *s, const char *name, srv_problem *pb)
{
    if (!skies_enabled(s))
        problem_set(pb, PB_UNKNOWN_SKY, "sky.image",
                    "sky.image names a stored sky, and this server stores none (no --data-dir)");
    else
        problem_set(pb, PB_UNKNOWN_SKY, "sky.image",
                    "no stored sky named \"%.63s\" (see GET /v1/skies)", name);
    snprintf(pb->allowed, sizeof pb->allowed, "%s", SRV_SKY_IMAGE_RULE);
    return -1;
}

int skies_scene_hash(srv_skies *s, const sr_scene *scene, uint64_t *hash, srv_problem *pb)
{
    *hash = 0;
    if (scene->sky.kind != SR_SKY_IMAGE)
        return 0;
    pthread_mutex_lock(&s->lock);
    entry *e = find(s, scene->sky.image);
    if (e)
        *hash = e->hash;
    pthread_mutex_unlock(&s->lock);
    return e ? 0 : not_stored(s, scene->sky.image, pb);
}

static int acquire_builtin(srv_skies *s, sr_sky_kind kind, srv_sky_ref **ref, srv_problem *pb)
{
    if ((size_t)kind >= sizeof s->builtin / sizeof s->builtin[0])
        return problem_set(pb, PB_INVALID_SCENE, "sky.kind", "unknown sky.kind");
    pthread_mutex_lock(&s->lock);
    srv_sky_ref *r = s->builtin[kind] ? ref_retain(s->builtin[kind]) : NULL;
    pthread_mutex_unlock(&s->lock);
    if (!r) { /* bsc: read the catalogue once, outside the lock */
        srv_sky_ref *built = build_builtin(kind, pb);
        if (!built)
            return -1;
        pthread_mutex_lock(&s->lock);
        if (!s->builtin[kind])
            s->builtin[kind] = ref_retain(built);
        r = ref_retain(s->builtin[kind]);
        pthread_mutex_unlock(&s->lock);
        sky_ref_release(built);
    }
    *ref = r;
    return 0;
}

/* Keeps at most SKY_KEEP_DECODED decoded images in the table (lock held). */
static void trim_decoded(srv_skies *s)
{
    for (;;) {
        size_t kept = 0;
        entry *oldest = NULL;
        for (size_t i = 0; i < s->n; i++)
            if (s->entries[i].decoded) {
                kept++;
                if (!oldest || s->entries[i].last_used < oldest->last_used)
                    oldest = &s->entries[i];
            }
        if (kept <= SKY_KEEP_DECODED || !oldest)
            return;
        sky_ref_release(oldest->decoded);
        oldest->decoded = NULL;
    }
}

int skies_acquire(srv_skies *s, const sr_scene *scene, srv_sky_ref **ref, uint64_t *hash,
                  srv_problem *pb)
{
    *ref = NULL;
    *hash = 0;
    if (scene->sky.kind != SR_SKY_IMAGE)
        return acquire_builtin(s, scene->sky.kind, ref, pb);

    pthread_rwlock_rdlock(&s->files); /* the files cannot change until we unlock */
    pthread_mutex_lock(&s->lock);
    entry *e = find(s, scene->sky.image);
    srv_sky_ref *r = NULL;
    if (e) {
        *hash = e->hash;
        e->last_used = ++s->clock;
        if (e->decoded)
            r = ref_retain(e->decoded);
    }
    pthread_mutex_unlock(&s->lock);
    int rc = 0;
    if (!e) {
        rc = not_stored(s, scene->sky.image, pb);
    } else if (!r) {
        sr_sky *sky = NULL;
        sr_error err = {0};
        atomic_fetch_add(&s->decodes, 1);
        sr_status st = sr_sky_from_scene(scene, s->dir, &sky, &err);
        if (st != SR_OK) {
            rc = problem_from_sr(pb, st, &err);
        } else if (!(r = ref_new(sky))) {
            rc = problem_set(pb, PB_OUT_OF_MEMORY, "sky.image", "out of memory");
        } else {
            pthread_mutex_lock(&s->lock);
            e = find(s, scene->sky.image); /* unchanged: PUT and DELETE need the write lock */
            if (e && !e->decoded) {
                e->decoded = ref_retain(r);
                trim_decoded(s);
            }
            pthread_mutex_unlock(&s->lock);
        }
    }
    pthread_rwlock_unlock(&s->files);
    *ref = r;
    return rc;
}

/* --------------------------------------------------------------- changes */

static int storage_off(srv_problem *pb)
{
    return problem_set(pb, PB_FORBIDDEN, "", "sky uploads are off on this server: it stores no skies (start it "
                                             "with --data-dir DIR and --admin-token-file FILE)");
}

static int bad_name(const char *name, srv_problem *pb)
{
    problem_set(pb, PB_INVALID_SKY_NAME, "name",
                "a sky name must match %s: a letter or digit, then letters, digits, '_', '.' or '-', "
                "at most 63 in all, no \"..\" (got \"%.63s\")",
                SR_SKY_NAME_PATTERN, name);
    snprintf(pb->allowed, sizeof pb->allowed, "%s", SR_SKY_NAME_PATTERN);
    return -1;
}

static int write_file(const char *path, const uint8_t *data, size_t len)
{
    int fd = open(path, O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
    if (fd < 0)
        return -1;
    size_t done = 0;
    while (done < len) {
        ssize_t n = write(fd, data + done, len - done);
        if (n < 0 && errno == EINTR)
            continue;
        if (n <= 0)
            break;
        done += (size_t)n;
    }
    int ok = done == len && fsync(fd) == 0;
    ok = close(fd) == 0 && ok;
    if (!ok)
        unlink(path);
    return ok ? 0 : -1;
}

static int sync_dir(const char *dir)
{
    int fd = open(dir, O_RDONLY | O_DIRECTORY | O_CLOEXEC);
    if (fd < 0)
        return -1;
    int rc = fsync(fd);
    close(fd);
    return rc;
}

static json_t *entry_json(const entry *e)
{
    char etag[24], url[96];
    snprintf(etag, sizeof etag, "\"%016llx\"", (unsigned long long)e->hash);
    snprintf(url, sizeof url, "/v1/skies/%s", e->name);
    return json_pack("{s:s, s:I, s:i, s:i, s:s, s:s}", "name", e->name, "bytes", (json_int_t)e->bytes,
                     "width", e->width, "height", e->height, "etag", etag, "url", url);
}

int skies_check_name(const srv_skies *s, const char *name, srv_problem *pb)
{
    if (!skies_enabled(s))
        return storage_off(pb);
    return srv_sky_name_ok(name) ? 0 : bad_name(name, pb);
}

/* Bytes stored now, in all and by owner (the lock held). */
static void usage_locked(const srv_skies *s, const char *owner, const char *except, long *all, long *mine)
{
    *all = *mine = 0;
    for (size_t i = 0; i < s->n; i++) {
        if (except && strcmp(s->entries[i].name, except) == 0)
            continue; /* the sky a PUT replaces */
        *all += s->entries[i].bytes;
        if (owner && strcmp(s->entries[i].owner, owner) == 0)
            *mine += s->entries[i].bytes;
    }
}

static int write_owner(const srv_skies *s, const char *name, const char *owner)
{
    char path[PATH_MAX + 128], tmp[PATH_MAX + 160];
    owner_path(s, name, path, sizeof path);
    snprintf(tmp, sizeof tmp, "%s/" TMP_PREFIX "%s" OWNER_SUFFIX, s->dir, name);
    char text[48];
    int n = snprintf(text, sizeof text, "%s\n", owner ? owner : "");
    unlink(tmp);
    if (write_file(tmp, (const uint8_t *)text, (size_t)n) != 0)
        return -1;
    return rename(tmp, path);
}

int skies_put(srv_skies *s, const char *name, const uint8_t *data, size_t len, const char *owner, int *created,
              json_t **info, srv_problem *pb)
{
    *created = 0;
    *info = NULL;
    if (skies_check_name(s, name, pb) != 0)
        return -1;
    if ((long)len > s->lim.max_bytes)
        return problem_limit(pb, PB_BODY_TOO_LARGE, "body", "sky-max-bytes", (double)s->lim.max_bytes,
                             "the sky is %zu bytes; this server takes at most %ld (--sky-max-bytes)", len,
                             s->lim.max_bytes);
    if (len < sizeof png_signature || memcmp(data, png_signature, sizeof png_signature) != 0)
        return problem_set(pb, PB_NOT_PNG, "body", "the body does not start with the PNG signature");

    /* Decode once (the io layer bounds the file by what its pixels need and
     * checks the limits before it decodes) so a stored sky is known to render. */
    float *rgb = NULL;
    int w = 0, h = 0;
    sr_error err = {0};
    sr_status st = sr_png_decode_rgbf(data, len, (int)s->lim.max_side, s->lim.max_pixels, &rgb, &w, &h, &err);
    free(rgb);
    if (st != SR_OK) {
        if (st == SR_ENOMEM)
            return problem_from_sr(pb, st, &err);
        return problem_set(pb, PB_INVALID_PNG, "body",
                           "%s (limits: --sky-max-side %ld, --sky-max-pixels %ld)", err.message,
                           (long)s->lim.max_side, s->lim.max_pixels);
    }

    pthread_mutex_lock(&s->lock);
    int exists = find(s, name) != NULL;
    size_t count = s->n;
    long all, mine;
    usage_locked(s, owner, name, &all, &mine);
    pthread_mutex_unlock(&s->lock);
    if (!exists && (long)count >= s->lim.max_skies)
        return problem_limit(pb, PB_STORAGE_FULL, "name", "max-skies", (double)s->lim.max_skies,
                             "the sky store is full (%zu skies; --max-skies %ld): delete one first", count,
                             s->lim.max_skies);
    if (all + (long)len > s->lim.store_bytes)
        return problem_limit(pb, PB_STORAGE_FULL, "body", "sky-store-bytes", (double)s->lim.store_bytes,
                             "the stored skies hold %ld bytes; with this one (%zu) they would pass the store's "
                             "%ld (--sky-store-bytes): delete one first",
                             all, len, s->lim.store_bytes);
    if (mine + (long)len > s->lim.quota_bytes)
        return problem_limit(pb, PB_STORAGE_FULL, "body", "sky-quota-bytes", (double)s->lim.quota_bytes,
                             "the skies credential %s stored hold %ld bytes; with this one (%zu) they would pass its "
                             "quota of %ld (--sky-quota-bytes)",
                             owner ? owner : "-", mine, len, s->lim.quota_bytes);

    char tmp[PATH_MAX + 128], final[PATH_MAX + 128];
    snprintf(tmp, sizeof tmp, "%s/" TMP_PREFIX "%s-%ld-%u.png", s->dir, name, (long)getpid(),
             atomic_fetch_add(&s->tmp_counter, 1));
    snprintf(final, sizeof final, "%s/%s.png", s->dir, name);
    if (write_file(tmp, data, len) != 0)
        return problem_set(pb, PB_IO_ERROR, "", "cannot write the sky: %s", strerror(errno));

    pthread_rwlock_wrlock(&s->files);
    int rc = 0;
    if (rename(tmp, final) != 0) {
        rc = problem_set(pb, PB_IO_ERROR, "", "cannot store the sky: %s", strerror(errno));
        unlink(tmp);
    } else {
        /* after the sky itself: a crash between the two leaves a sky that
         * counts against the store but no credential's quota, never an owner
         * without its sky */
        write_owner(s, name, owner);
        sync_dir(s->dir);
        pthread_mutex_lock(&s->lock);
        entry *e = find(s, name);
        *created = e == NULL;
        if (!e)
            e = add(s, name);
        if (e) {
            sky_ref_release(e->decoded);
            e->decoded = NULL;
            e->hash = srv_fnv1a(SRV_FNV_SEED, data, len);
            e->bytes = (long)len;
            e->width = w;
            e->height = h;
            snprintf(e->owner, sizeof e->owner, "%s", owner ? owner : "");
            *info = entry_json(e);
        } else {
            rc = problem_set(pb, PB_OUT_OF_MEMORY, "", "out of memory");
        }
        pthread_mutex_unlock(&s->lock);
    }
    pthread_rwlock_unlock(&s->files);
    return rc;
}

int skies_delete(srv_skies *s, const char *name, srv_problem *pb)
{
    if (!skies_enabled(s))
        return storage_off(pb);
    if (!srv_sky_name_ok(name))
        return bad_name(name, pb);
    char path[PATH_MAX + 128];
    snprintf(path, sizeof path, "%s/%s.png", s->dir, name);
    pthread_rwlock_wrlock(&s->files);
    pthread_mutex_lock(&s->lock);
    entry *e = find(s, name);
    int rc = 0;
    if (!e) {
        rc = problem_set(pb, PB_NOT_FOUND, "name", "no stored sky named \"%s\"", name);
    } else if (unlink(path) != 0 && errno != ENOENT) {
        rc = problem_set(pb, PB_IO_ERROR, "", "cannot delete the sky: %s", strerror(errno));
    } else {
        char owner[PATH_MAX + 128];
        owner_path(s, name, owner, sizeof owner);
        unlink(owner);
        drop(s, e);
    }
    pthread_mutex_unlock(&s->lock);
    if (rc == 0)
        sync_dir(s->dir);
    pthread_rwlock_unlock(&s->files);
    return rc;
}

int skies_open_file(srv_skies *s, const char *name, int *fd, size_t *size, uint64_t *hash,
                    srv_problem *pb)
{
    *fd = -1;
    if (!skies_enabled(s) || !srv_sky_name_ok(name))
        return problem_set(pb, PB_NOT_FOUND, "name", "no stored sky named \"%.63s\"", name);
    char path[PATH_MAX + 128];
    snprintf(path, sizeof path, "%s/%s.png", s->dir, name);
    pthread_rwlock_rdlock(&s->files);
    pthread_mutex_lock(&s->lock);
    entry *e = find(s, name);
    if (e)
        *hash = e->hash;
    pthread_mutex_unlock(&s->lock);
    int rc = 0;
    struct stat st;
    if (!e) {
        rc = problem_set(pb, PB_NOT_FOUND, "name", "no stored sky named \"%s\"", name);
    } else if ((*fd = open(path, O_RDONLY | O_CLOEXEC)) < 0 || fstat(*fd, &st) != 0) {
        rc = problem_set(pb, PB_IO_ERROR, "", "cannot read the sky: %s", strerror(errno));
        if (*fd >= 0)
            close(*fd);
        *fd = -1;
    } else {
        *size = (size_t)st.st_size;
    }
    pthread_rwlock_unlock(&s->files);
    return rc;
}

static int by_name(const void *a, const void *b)
{
    return strcmp(json_string_value(json_object_get(*(json_t *const *)a, "name")),
                  json_string_value(json_object_get(*(json_t *const *)b, "name")));
}

json_t *skies_list_json(srv_skies *s)
{
    json_t *builtin = json_array(), *stored = json_array();
    const sr_param *kind = sr_param_find("sky.kind");
    for (size_t i = 0; kind && kind->choices && kind->choices[i]; i++)
        if (i != SR_SKY_IMAGE)
            json_array_append_new(builtin, json_string(kind->choices[i]));
    pthread_mutex_lock(&s->lock);
    size_t n = s->n;
    json_t **items = calloc(n ? n : 1, sizeof *items);
    for (size_t i = 0; items && i < n; i++)
        items[i] = entry_json(&s->entries[i]);
    pthread_mutex_unlock(&s->lock);
    if (items) {
        size_t m = 0;
        for (size_t i = 0; i < n; i++)
            if (items[i])
                items[m++] = items[i];
        qsort(items, m, sizeof *items, by_name);
        for (size_t i = 0; i < m; i++)
            json_array_append_new(stored, items[i]);
        free(items);
    }
    pthread_mutex_lock(&s->lock);
    long all, mine;
    usage_locked(s, NULL, NULL, &all, &mine);
    pthread_mutex_unlock(&s->lock);
    return json_pack("{s:b, s:o, s:o, s:I, s:I}", "storage", skies_enabled(s), "builtin", builtin, "stored", stored,
                     "store_bytes", (json_int_t)all, "store_limit", (json_int_t)s->lim.store_bytes);
}

long skies_decodes(const srv_skies *s) { return s ? atomic_load(&((srv_skies *)s)->decodes) : 0; }
