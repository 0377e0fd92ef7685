/* png_io.c — PNG encode (8-bit RGB into memory) and decode (any PNG into RGB
 * floats), through libpng 1.6.
 *
 * Owns: the libpng calls, their setjmp error paths and the size limits on
 * decode. Must not: print (libpng warnings are swallowed, errors become
 * sr_error values), keep state across calls, or decode an image before its
 * dimensions passed the caller's limits.
 *
 * Encoding: libpng writes the header, text and end chunks; the image data
 * is filtered and deflated here, in strips on several threads, and handed
 * to libpng as IDAT chunks (png_write_chunk_*): libpng's row path is one
 * thread and spends half its time choosing filters. Fixed settings and no
 * tIME chunk, so the same pixels and scene give the same bytes on any
 * thread count (for one zlib build). Level and filters: see ENCODE_LEVEL.
 *
 * Decoding keeps the file's own encoding: samples are returned as stored,
 * divided by 255 (8-bit) or 65535 (16-bit), and gAMA, sRGB, cHRM and iCCP are
 * ignored. That is why this uses libpng's low-level reader and not the
 * simplified png_image API: the latter's 8-bit output converts 16-bit files
 * (which it takes as linear) to sRGB, and its 16-bit output converts 8-bit
 * files to linear; either is a gamma change. Palette and gray are expanded to
 * RGB, 1/2/4-bit samples to 8 bits, and tRNS to alpha; alpha is composited on
 * black in the file's encoding (rgb * a): a transparent sky is empty space.
 */
#include <errno.h>
#include <png.h>
#include <zlib.h>
#include <omp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <limits.h>
#include <sys/stat.h>
#ifdef __SSE2__
#include <emmintrin.h>
#endif

#include "symray_io.h"

/* How the image data is compressed: see the strips below. ENCODE_LEVEL and
 * ENCODE_STRATEGY were measured on 1920x1080 renders (build/bench_png
 * --sweep; libpng's own row path, CPU ms / bytes, one core):
 *                  none+default  fast+default   fast+rle     up+rle
 *   stars           14 / 297 k   31 / 327 k   30 / 256 k   16 / 267 k
 *   four-color      12 / 221 k   30 / 225 k   29 / 187 k   15 / 213 k
 *   grid            17 / 444 k   34 / 442 k   32 / 453 k   19 / 498 k
 * (fast: libpng's adaptive choice among NONE, SUB and UP, which is what
 * symray used at level 1 before, 327 kB for the default frame.) Levels 2-6
 * save up to 20 % for 1.1-2x the time; PAETH and the all-five choice are
 * larger at level 1. No filter is cheaper and smaller on these skies, but
 * was 2.3x larger on a photographic image sky (640x360: 456 k against
 * 202 k), and rle is 20 % smaller on stars but 3 % larger on the grid.
 * Chosen: the adaptive NONE/SUB/UP choice (computed here, far cheaper than
 * libpng's) at level 1, the default strategy. */
#define ENCODE_LEVEL 1
#define ENCODE_STRATEGY Z_DEFAULT_STRATEGY

/* The image data is deflated in strips of whole rows, each on its own
 * thread, as pigz does: every strip is primed with the 32 KiB of filtered
 * data before it (deflateSetDictionary), ends on a byte boundary
 * (Z_SYNC_FLUSH; the last one Z_FINISH), and the strips join into one zlib
 * stream under one header, the adler32 of the whole joined from the strips'
 * (adler32_combine). A strip's rows are fixed by the width alone, so the
 * bytes do not depend on the thread count; each strip filters its own rows
 * and those of its dictionary, so strips never wait for each other. A
 * thread keeps its deflate state and filter buffer from strip to strip
 * (deflateReset: fresh ones cost a tenth of the time in page faults). One
 * thread encodes the default 1080p frame in 0.56x the CPU of libpng's own
 * level-1 path (build/bench_png, same run). About this many filtered bytes
 * a strip: 24 strips in a 1080p frame, 5 bytes of flush each. */
#define STRIP_BYTES (256u << 10)
#define DICT_BYTES 32768u

/* Largest chunk libpng may allocate for metadata on decode (its own default
 * is 8,000,000; set here so the bound does not depend on the build). */
#define DECODE_CHUNK_MAX (8u << 20)
/* A PNG is bounded by what its pixels need: its image data at most zlib's
 * compressBound of the raw rows (even stored, uncompressed blocks fit), its
 * ancillary chunks (text, ICC profile, ...) at most this many bytes in all,
 * and at most this many chunks. */
#define DECODE_ANCILLARY_MAX (1u << 20)
#define DECODE_MAX_CHUNKS 65536

/* One call's state, shared by the libpng callbacks (error and I/O pointer). */
typedef struct {
    sr_bytes *out;         /* encode */
    const uint8_t *data;   /* decode */
    size_t len, pos;
    int out_of_memory;
    char message[160];     /* libpng's error text */
} png_ctx;

static void on_error(png_structp png, png_const_charp msg) {
    png_ctx *ctx = png_get_error_ptr(png);
    snprintf(ctx->message, sizeof ctx->message, "%s", msg ? msg : "unknown error");
    png_longjmp(png, 1);
}

static void on_warning(png_structp png, png_const_charp msg) {
    (void)png;
    (void)msg; /* the library never prints */
}

/* ------------------------------------------------------------------ encode */

static int bytes_reserve(sr_bytes *b, size_t extra) {
    if (extra > SIZE_MAX - b->len) return -1;
    size_t need = b->len + extra;
    if (need <= b->cap) return 0;
    size_t cap = b->cap ? b->cap : 4096;
    while (cap < need) cap = cap > SIZE_MAX / 2 ? need : cap * 2;
    uint8_t *p = realloc(b->data, cap);
    if (!p) return -1;
    b->data = p;
    b->cap = cap;
    return 0;
}

static void write_bytes(png_structp png, png_bytep data, size_t n) {
    png_ctx *ctx = png_get_io_ptr(png);
    if (bytes_reserve(ctx->out, n) != 0) {
        ctx->out_of_memory = 1;
        png_error(png, "out of memory");
    }
    memcpy(ctx->out->data + ctx->out->len, data, n);
    ctx->out->len += n;
}

static void flush_bytes(png_structp png) { (void)png; }

static int is_ascii(const char *s) {
    for (; *s; s++)
        if ((unsigned char)*s >= 0x80) return 0;
    return 1;
}

/* PNG filter types (the spec's numbers). */
enum { FILTER_NONE = 0, FILTER_SUB = 1, FILTER_UP = 2 };

/* The cost of a filtered row as libpng judges it: the sum of the bytes
 * a[i] - b[i] (b NULL: a[i]) read as signed magnitudes, min(d, 256 - d):
 * small differences compress well. SSE2 (every x86-64) sums 16 at a time
 * (psadbw); the compiler's own vectors at -O2 were 10x slower. */
static uint64_t magnitude_sum(const uint8_t *a, const uint8_t *b, size_t n) {
    uint64_t sum = 0;
    size_t i = 0;
#ifdef __SSE2__
    const __m128i zero = _mm_setzero_si128();
    __m128i acc = zero;
    for (; i + 16 <= n; i += 16) {
        __m128i d = _mm_loadu_si128((const __m128i *)(a + i));
        if (b) d = _mm_sub_epi8(d, _mm_loadu_si128((const __m128i *)(b + i)));
        acc = _mm_add_epi64(acc, _mm_sad_epu8(_mm_min_epu8(d, _mm_sub_epi8(zero, d)), zero));
    }
    sum = (uint64_t)_mm_cvtsi128_si64(acc) + (uint64_t)_mm_cvtsi128_si64(_mm_unpackhi_epi64(acc, acc));
#endif
    for (; i < n; i++) {
        uint8_t d = (uint8_t)(a[i] - (b ? b[i] : 0));
        sum += d < 128 ? d : 256u - d;
    }
    return sum;
}

/* Adler-32 (RFC 1950) of n bytes after a running value, as zlib's adler32
 * gives it: SSE2 sums 16 bytes at a time (psadbw for the plain sum, pmaddwd
 * for the weighted one), 3-4x zlib's scalar loop, which was a tenth of the
 * encoder's time. Blocks of at most 5552 bytes keep every lane in range. */
static uLong adler32_fast(uLong adler, const uint8_t *p, size_t n) {
    const uint32_t MOD = 65521;
    uint32_t a = adler & 0xffff, b = adler >> 16;
    while (n > 0) {
        size_t block = n < 5552 ? n : 5552, i = 0;
#ifdef __SSE2__
        size_t chunks = block / 16;
        if (chunks) {
            const __m128i zero = _mm_setzero_si128();
            const __m128i w_hi = _mm_setr_epi16(16, 15, 14, 13, 12, 11, 10, 9), w_lo = _mm_setr_epi16(8, 7, 6, 5, 4, 3, 2, 1);
            __m128i s1 = zero, ps = zero, s2 = zero;
            for (size_t j = 0; j < chunks; j++) {
                __m128i x = _mm_loadu_si128((const __m128i *)(p + 16 * j));
                ps = _mm_add_epi64(ps, s1); /* the sums before this chunk, 16 times each */
                s1 = _mm_add_epi64(s1, _mm_sad_epu8(x, zero));
                s2 = _mm_add_epi32(s2, _mm_madd_epi16(_mm_unpacklo_epi8(x, zero), w_hi));
                s2 = _mm_add_epi32(s2, _mm_madd_epi16(_mm_unpackhi_epi8(x, zero), w_lo));
            }
            uint32_t w[4], q[4];
            _mm_storeu_si128((__m128i *)w, s2);
            uint64_t sum1 = (uint64_t)_mm_cvtsi128_si64(s1) + (uint64_t)_mm_cvtsi128_si64(_mm_unpackhi_epi64(s1, s1));
            _mm_storeu_si128((__m128i *)q, ps);
            uint64_t prev = ((uint64_t)q[0] | (uint64_t)q[1] << 32) + ((uint64_t)q[2] | (uint64_t)q[3] << 32);
            i = 16 * chunks;
            b = (uint32_t)((b + (uint64_t)i * a + 16 * prev + w[0] + w[1] + w[2] + w[3]) % MOD);
            a = (uint32_t)((a + sum1) % MOD);
        }
#endif
        for (; i < block; i++) {
            a += p[i];
            b += a;
        }
        a %= MOD;
        b %= MOD;
        p += block;
        n -= block;
    }
    return (uLong)b << 16 | a;
}

static void subtract(const uint8_t *restrict a, const uint8_t *restrict b, uint8_t *restrict out, size_t n) {
    for (size_t i = 0; i < n; i++) out[i] = (uint8_t)(a[i] - b[i]);
}

/* One row of n bytes into out (its filter byte, then n bytes): the
 * cheapest of NONE, SUB and UP by magnitude_sum, ties to the earlier.
 * prev is the row above (NULL for the first). */
static void filter_row(const uint8_t *restrict row, const uint8_t *restrict prev, size_t n, uint8_t *restrict out) {
    size_t lead = n < 3 ? n : 3; /* SUB's first pixel has no left neighbour */
    uint64_t none = magnitude_sum(row, NULL, n);
    uint64_t sub = magnitude_sum(row, NULL, lead) + magnitude_sum(row + lead, row, n - lead);
    uint64_t up = prev ? magnitude_sum(row, prev, n) : UINT64_MAX;
    int type = sub < none && sub <= up ? FILTER_SUB : up < none && up < sub ? FILTER_UP : FILTER_NONE;
    out[0] = (uint8_t)type;
    if (type == FILTER_SUB) {
        memcpy(out + 1, row, lead);
        subtract(row + lead, row, out + 1 + lead, n - lead);
    } else if (type == FILTER_UP) {
        subtract(row, prev, out + 1, n);
    } else {
        memcpy(out + 1, row, n);
    }
}

/* One strip's compressed bytes. */
typedef struct {
    uint8_t *data;
    size_t len;
    uLong adler; /* of the strip's filtered bytes */
    int failed;
} strip;

/* What a thread reuses from strip to strip: its deflate state (reset, not
 * made anew: a new one is ~270 KiB of fresh pages) and its filter buffer. */
typedef struct {
    z_stream z;
    int ready;
    uint8_t *filtered;
} strip_worker;

/* Deflates filtered[from, to) (raw deflate), primed with what comes before. */
static void deflate_strip(strip_worker *wk, const uint8_t *filtered, size_t from, size_t to, int last, strip *out) {
    z_stream *z = &wk->z;
    out->failed = 1;
    if (deflateReset(z) != Z_OK) return;
    size_t dict = from < DICT_BYTES ? from : DICT_BYTES;
    size_t cap = deflateBound(z, (uLong)(to - from)) + 16; /* + the flush's empty stored block */
    out->data = malloc(cap);
    if (out->data && (dict == 0 || deflateSetDictionary(z, filtered + from - dict, (uInt)dict) == Z_OK)) {
        z->next_in = (Bytef *)(filtered + from);
        z->avail_in = (uInt)(to - from);
        int rc;
        do { /* one call fits the bound; the loop only guards it */
            if (out->len == cap) {
                uint8_t *p = cap <= SIZE_MAX / 2 ? realloc(out->data, cap * 2) : NULL;
                if (!p) break;
                out->data = p;
                cap *= 2;
            }
            z->next_out = out->data + out->len;
            z->avail_out = (uInt)(cap - out->len);
            rc = deflate(z, last ? Z_FINISH : Z_SYNC_FLUSH);
            out->len = cap - z->avail_out;
        } while (rc == Z_OK && (z->avail_out == 0 || (last && z->avail_in > 0)));
        if (z->avail_in == 0 && (last ? rc == Z_STREAM_END : rc == Z_OK && z->avail_out > 0)) {
            out->adler = adler32_fast(1, filtered + from, to - from);
            out->failed = 0;
        }
    }
}

/* Strip k of the image (rows rows a strip, before rows of dictionary ahead
 * of each): its rows filtered, after the rows before them that its
 * dictionary needs (filtered again here, so that no strip waits for
 * another), and deflated. */
static void compress_strip(strip_worker *wk, const uint8_t *rgb, size_t n, int height, int rows, int before, int k,
                           strip *out) {
    size_t line = n + 1;
    int j0 = k * rows, j1 = j0 + rows < height ? j0 + rows : height;
    int b = before < j0 ? before : j0;
    out->failed = 1;
    if (!wk->ready) return;
    for (int j = j0 - b; j < j1; j++)
        filter_row(rgb + (size_t)j * n, j ? rgb + (size_t)(j - 1) * n : NULL, n, wk->filtered + (size_t)(j - j0 + b) * line);
    deflate_strip(wk, wk->filtered, (size_t)b * line, (size_t)(b + j1 - j0) * line, j1 == height, out);
}

/* The whole image as strips of one zlib stream's deflate data. Returns the
 * strip count (*strips malloc'd), or 0 out of memory. */
static int compress_image(const uint8_t *rgb, int width, int height, int threads, strip **strips,
                          uLong *adler) {
    size_t n = (size_t)width * 3, line = n + 1;
    int rows = (int)(STRIP_BYTES / line) > 0 ? (int)(STRIP_BYTES / line) : 1;
    int before = (int)((DICT_BYTES + line - 1) / line);
    int count = (height + rows - 1) / rows;
    strip *s = calloc((size_t)count, sizeof *s);
    if (!s) return 0;
#pragma omp parallel num_threads(threads > 0 ? threads : omp_get_max_threads())
    {
        strip_worker wk;
        memset(&wk, 0, sizeof wk);
        wk.filtered = malloc((size_t)(before + rows) * line);
        wk.ready = wk.filtered && deflateInit2(&wk.z, ENCODE_LEVEL, Z_DEFLATED, -15, 8, ENCODE_STRATEGY) == Z_OK;
#pragma omp for schedule(dynamic, 1)
        for (int k = 0; k < count; k++) compress_strip(&wk, rgb, n, height, rows, before, k, &s[k]);
        if (wk.ready) deflateEnd(&wk.z);
        free(wk.filtered);
    }
    uLong a = adler32(0L, Z_NULL, 0);
    int failed = 0;
    for (int k = 0; !failed && k < count; k++) {
        failed = s[k].failed;
        int strip_rows = k + 1 < count ? rows : height - k * rows;
        a = adler32_combine(a, s[k].adler, (z_off_t)((size_t)strip_rows * line));
    }
    if (failed) {
        for (int k = 0; k < count; k++) free(s[k].data);
        free(s);
        return 0;
    }
    *strips = s;
    *adler = a;
    return count;
}

/* Every libpng write call, under one setjmp. Nothing here is allocated or
 * changed after setjmp that the error branch needs: it only returns. The
 * image data goes out as one IDAT chunk a strip: the zlib header before the
 * first strip's bytes, the adler32 after the last's. */
static int write_png(png_structp png, png_infop info, png_ctx *ctx, const strip *strips, int count,
                     uLong adler, int width, int height, const char *scene_json) {
    if (setjmp(png_jmpbuf(png))) return -1;
    png_set_write_fn(png, ctx, write_bytes, flush_bytes);
    png_set_IHDR(png, info, (png_uint_32)width, (png_uint_32)height, 8, PNG_COLOR_TYPE_RGB,
                 PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
    png_text text[2];
    memset(text, 0, sizeof text);
    text[0].compression = PNG_TEXT_COMPRESSION_NONE;
    text[0].key = (png_charp) "Software";
    text[0].text = (png_charp) "symray " SYMRAY_VERSION;
    int n_text = 1;
    if (scene_json) {
        /* tEXt is Latin-1: a scene with non-ASCII bytes goes in iTXt (UTF-8). */
        text[1].compression = is_ascii(scene_json) ? PNG_TEXT_COMPRESSION_NONE : PNG_ITXT_COMPRESSION_NONE;
        text[1].key = (png_charp) "symray:scene";
        text[1].text = (png_charp)scene_json;
        n_text = 2;
    }
    png_set_text(png, info, text, n_text); /* before png_write_info: ahead of IDAT */
    png_write_info(png, info);
    /* CMF: deflate, 32 KiB window; FLG: FLEVEL 0 (fastest), no dictionary, FCHECK */
    const uint8_t head[2] = {0x78, 0x01};
    const uint8_t tail[4] = {(uint8_t)(adler >> 24), (uint8_t)(adler >> 16), (uint8_t)(adler >> 8), (uint8_t)adler};
    for (int k = 0; k < count; k++) {
        size_t extra = (k == 0 ? sizeof head : 0) + (k + 1 == count ? sizeof tail : 0);
        if (strips[k].len > PNG_UINT_31_MAX - extra) png_error(png, "a strip is too large for one chunk");
        png_write_chunk_start(png, (png_const_bytep) "IDAT", (png_uint_32)(strips[k].len + extra));
        if (k == 0) png_write_chunk_data(png, head, sizeof head);
        png_write_chunk_data(png, strips[k].data, strips[k].len);
        if (k + 1 == count) png_write_chunk_data(png, tail, sizeof tail);
        png_write_chunk_end(png);
    }
    /* png_write_end would refuse: libpng did not see its own IDAT. IEND is empty. */
    png_write_chunk(png, (png_const_bytep) "IEND", NULL, 0);
    return 0;
}

sr_status sr_png_encode_rgb8(const uint8_t *rgb, int width, int height, const char *scene_json,
                             sr_bytes *out, sr_error *err) {
    return sr_png_encode_rgb8_threads(rgb, width, height, scene_json, 1, out, err);
}

sr_status sr_png_encode_rgb8_threads(const uint8_t *rgb, int width, int height, const char *scene_json,
                                     int threads, sr_bytes *out, sr_error *err) {
    if (!out) return sr_fail(err, SR_ERR_INTERNAL, "", "the PNG output buffer is NULL");
    if (!rgb || width <= 0 || height <= 0)
        return sr_fail(err, SR_ERR_INTERNAL, "", "a PNG needs pixels and a size of at least 1x1 (got %dx%d)",
                            width, height);
    if ((size_t)width > PNG_UINT_31_MAX / 3 || (size_t)height > PNG_UINT_31_MAX)
        return sr_fail(err, SR_ERR_LIMIT, "", "image %dx%d is too large for PNG", width, height);
    strip *strips = NULL;
    uLong adler = 0;
    int count = compress_image(rgb, width, height, threads, &strips, &adler);
    if (!count) return sr_fail(err, SR_ERR_MEMORY, "", "out of memory compressing a %dx%d PNG", width, height);
    png_ctx ctx = {.out = out};
    size_t len0 = out->len;
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, &ctx, on_error, on_warning);
    png_infop info = png ? png_create_info_struct(png) : NULL;
    int created = info != NULL, rc = -1;
    if (created) rc = write_png(png, info, &ctx, strips, count, adler, width, height, scene_json);
    png_destroy_write_struct(&png, created ? &info : NULL);
    for (int k = 0; k < count; k++) free(strips[k].data);
    free(strips);
    if (!created) return sr_fail(err, SR_ERR_MEMORY, "", "out of memory creating the PNG encoder");
    if (rc != 0) {
        out->len = len0; /* the buffer keeps its memory; the caller frees it */
        if (ctx.out_of_memory)
            return sr_fail(err, SR_ERR_MEMORY, "", "out of memory encoding a %dx%d PNG", width, height);
        return sr_fail(err, SR_ERR_INTERNAL, "", "PNG encoding failed: %s", ctx.message);
    }
    return SR_OK;
}

/* ------------------------------------------------------------------ decode */

static void read_bytes(png_structp png, png_bytep data, size_t n) {
    png_ctx *ctx = png_get_io_ptr(png);
    if (n > ctx->len - ctx->pos) png_error(png, "the file is truncated");
    memcpy(data, ctx->data + ctx->pos, n);
    ctx->pos += n;
}

/* Reads the chunks up to the first IDAT. */
static int read_header(png_structp png, png_infop info) {
    if (setjmp(png_jmpbuf(png))) return -1;
    png_read_info(png, info);
    return 0;
}

/* Sets the expansions; fills the decoded row layout. */
static int read_layout(png_structp png, png_infop info, int *passes, size_t *rowbytes,
                       int *channels, int *depth) {
    if (setjmp(png_jmpbuf(png))) return -1;
    int type = png_get_color_type(png, info);
    int bits = png_get_bit_depth(png, info);
    if (type == PNG_COLOR_TYPE_PALETTE) png_set_palette_to_rgb(png);
    if (type == PNG_COLOR_TYPE_GRAY && bits < 8) png_set_expand_gray_1_2_4_to_8(png);
    if (png_get_valid(png, info, PNG_INFO_tRNS)) png_set_tRNS_to_alpha(png);
    if (type == PNG_COLOR_TYPE_GRAY || type == PNG_COLOR_TYPE_GRAY_ALPHA) png_set_gray_to_rgb(png);
    *passes = png_set_interlace_handling(png);
    png_read_update_info(png, info);
    *rowbytes = png_get_rowbytes(png, info);
    *channels = png_get_channels(png, info);
    *depth = png_get_bit_depth(png, info);
    return 0;
}

/* Reads the pixels into rows (one reused row, or every row if interlaced). */
static int read_pixels(png_structp png, png_bytep *rows, int height, int interlaced,
                       float *out, size_t width, int channels, int depth) {
    if (setjmp(png_jmpbuf(png))) return -1;
    if (interlaced) png_read_image(png, rows);
    for (int j = 0; j < height; j++) {
        png_bytep row = interlaced ? rows[j] : rows[0];
        if (!interlaced) png_read_row(png, row, NULL);
        float *o = out + (size_t)j * width * 3;
        for (size_t i = 0; i < width; i++) {
            float v[4] = {0.0f, 0.0f, 0.0f, 1.0f};
            for (int c = 0; c < channels; c++) {
                if (depth == 16) {
                    const png_byte *p = row + (i * channels + c) * 2;
                    v[c] = (float)((p[0] << 8) | p[1]) / 65535.0f;
                } else {
                    v[c] = (float)row[i * channels + c] / 255.0f;
                }
            }
            float a = channels == 4 ? v[3] : 1.0f;
            o[i * 3 + 0] = v[0] * a;
            o[i * 3 + 1] = v[1] * a;
            o[i * 3 + 2] = v[2] * a;
        }
    }
    return 0;
}

/* Big-endian 32 bits at p. */
static unsigned long be32(const uint8_t *p)
{
    return (unsigned long)p[0] << 24 | (unsigned long)p[1] << 16 | (unsigned long)p[2] << 8 | p[3];
}

/* The bytes of filtered image data (a filter byte per row, per Adam7 pass
 * when interlaced) an IHDR implies; 0 if the header is not one. */
static unsigned long long raw_image_bytes(const uint8_t *ihdr)
{
    unsigned long w = be32(ihdr), h = be32(ihdr + 4);
    int depth = ihdr[8], type = ihdr[9], interlace = ihdr[12];
    int channels = type == 0 ? 1 : type == 2 ? 3 : type == 3 ? 1 : type == 4 ? 2 : type == 6 ? 4 : 0;
    if (!channels || !w || !h || (depth != 1 && depth != 2 && depth != 4 && depth != 8 && depth != 16))
        return 0;
    unsigned long long bits = (unsigned long long)channels * depth;
    if (!interlace)
        return (unsigned long long)h * (1 + ((unsigned long long)w * bits + 7) / 8);
    /* Adam7: pass p takes columns x0 + k dx and rows y0 + k dy */
    static const int x0[7] = {0, 4, 0, 2, 0, 1, 0}, dx[7] = {8, 8, 4, 4, 2, 2, 1};
    static const int y0[7] = {0, 0, 4, 0, 2, 0, 1}, dy[7] = {8, 8, 8, 4, 4, 2, 2};
    unsigned long long total = 0;
    for (int p = 0; p < 7; p++) {
        unsigned long long cols = w > (unsigned long)x0[p] ? (w - x0[p] + dx[p] - 1) / dx[p] : 0;
        unsigned long long rows = h > (unsigned long)y0[p] ? (h - y0[p] + dy[p] - 1) / dy[p] : 0;
        if (cols && rows)
            total += rows * (1 + (cols * bits + 7) / 8);
    }
    return total;
}

/* The checks made before libpng sees the data, all on the bytes as they
 * are: every chunk's claimed length must fit in what follows it (libpng
 * would otherwise allocate what a text chunk claims, up to 2 GiB for a
 * 41-byte file); the chunks are few and their metadata small; the image
 * data is no larger than its pixels can compress to and inflates to
 * exactly the size its header implies, never more (libpng inflates past
 * the last row to check the stream's end: 4 GiB of zeros behind a 64x32
 * image cost seconds of CPU). Inflating stops one byte past that size. */
static sr_status check_chunks(const uint8_t *data, size_t len, const char *F, sr_error *err)
{
    const uint8_t *ihdr = NULL;
    unsigned long long idat = 0, ancillary = 0;
    size_t chunks = 0;
    for (size_t at = 8; at + 8 <= len; chunks++) {
        unsigned long n = be32(data + at);
        if (n > len - at - 8 || len - at - 8 - n < 4)
            return sr_fail(err, SR_ERR_FORMAT, F,
                           "not a readable PNG: a chunk at byte %zu claims %lu bytes, %zu remain", at, n,
                           len - at - 8);
        const uint8_t *type = data + at + 4;
        if (chunks >= DECODE_MAX_CHUNKS)
            return sr_fail(err, SR_ERR_LIMIT, F, "the PNG has more than %d chunks", DECODE_MAX_CHUNKS);
        if (memcmp(type, "IHDR", 4) == 0 && n == 13)
            ihdr = data + at + 8;
        else if (memcmp(type, "IDAT", 4) == 0)
            idat += n;
        else if (type[0] & 0x20) /* lower-case first letter: ancillary */
            ancillary += n;
        if (memcmp(type, "IEND", 4) == 0)
            break;
        at += 12 + n;
    }
    if (ancillary > DECODE_ANCILLARY_MAX)
        return sr_fail(err, SR_ERR_LIMIT, F, "the PNG's ancillary chunks hold %llu bytes; at most %u are kept",
                       ancillary, DECODE_ANCILLARY_MAX);
    unsigned long long raw = ihdr ? raw_image_bytes(ihdr) : 0;
    if (!raw)
        return SR_OK; /* libpng reports the missing or bad header in its words */
    if (raw > (unsigned long long)ULONG_MAX / 2)
        return sr_fail(err, SR_ERR_LIMIT, F, "the PNG's image is too large");
    unsigned long long bound = compressBound((uLong)raw) + 64;
    if (idat > bound)
        return sr_fail(err, SR_ERR_LIMIT, F,
                       "the PNG's image data is %llu bytes, more than its pixels can take (%llu)", idat, bound);

    z_stream z;
    memset(&z, 0, sizeof z);
    if (inflateInit(&z) != Z_OK)
        return sr_fail(err, SR_ERR_MEMORY, F, "out of memory checking the PNG's image data");
    unsigned char sink[16384];
    unsigned long long out = 0;
    int zr = Z_OK;
    sr_status st = SR_OK;
    for (size_t at = 8; at + 8 <= len && zr != Z_STREAM_END && st == SR_OK;) {
        unsigned long n = be32(data + at);
        if (memcmp(data + at + 4, "IEND", 4) == 0)
            break;
        if (memcmp(data + at + 4, "IDAT", 4) == 0) {
            z.next_in = (Bytef *)(data + at + 8);
            z.avail_in = (uInt)n;
            while (z.avail_in > 0 && zr != Z_STREAM_END) {
                z.next_out = sink;
                z.avail_out = sizeof sink;
                zr = inflate(&z, Z_NO_FLUSH);
                out += sizeof sink - z.avail_out;
                if (zr != Z_OK && zr != Z_STREAM_END && zr != Z_BUF_ERROR) {
                    st = sr_fail(err, SR_ERR_FORMAT, F, "corrupt PNG image data: %s", z.msg ? z.msg : "zlib error");
                    break;
                }
                if (out > raw) {
                    st = sr_fail(err, SR_ERR_FORMAT, F,
                                 "the PNG's image data inflates beyond the %llu bytes its header implies", raw);
                    break;
                }
                if (zr == Z_BUF_ERROR && z.avail_out != 0)
                    break; /* needs the next chunk's input */
            }
        }
        at += 12 + n;
    }
    inflateEnd(&z);
    return st;
}

sr_status sr_png_decode_rgbf(const uint8_t *data, size_t len, int max_side, long max_pixels,
                             float **rgb, int *width, int *height, sr_error *err) {
    const char *F = "sky.image";
    if (!rgb || !width || !height) return sr_fail(err, SR_ERR_INTERNAL, F, "no output for the decoded image");
    *rgb = NULL;
    *width = *height = 0;
    if (max_side <= 0 || max_pixels <= 0)
        return sr_fail(err, SR_ERR_INTERNAL, F, "image limits must be positive (max_side %d, max_pixels %ld)",
                            max_side, max_pixels);
    if (!data || len < 8 || png_sig_cmp(data, 0, 8) != 0)
        return sr_fail(err, SR_ERR_FORMAT, F, "the data is not a PNG file (no PNG signature)");

    sr_status checked = check_chunks(data, len, F, err);
    if (checked != SR_OK)
        return checked;

    png_ctx ctx = {.data = data, .len = len};
    png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, &ctx, on_error, on_warning);
    png_infop info = png ? png_create_info_struct(png) : NULL;
    if (!info) {
        png_destroy_read_struct(&png, NULL, NULL);
        return sr_fail(err, SR_ERR_MEMORY, F, "out of memory creating the PNG decoder");
    }
    png_set_read_fn(png, &ctx, read_bytes);
    png_set_chunk_malloc_max(png, DECODE_CHUNK_MAX);
    float *out = NULL;
    png_bytep raw = NULL, *rows = NULL;
    sr_status st = SR_OK;

    if (read_header(png, info) != 0) {
        st = sr_fail(err, SR_ERR_FORMAT, F, "not a readable PNG: %s", ctx.message);
        goto done;
    }
    png_uint_32 w = png_get_image_width(png, info), h = png_get_image_height(png, info);
    if (w > (png_uint_32)max_side || h > (png_uint_32)max_side) {
        st = sr_fail(err, SR_ERR_LIMIT, F, "image is %lux%lu pixels; the limit is %d pixels per side",
                          (unsigned long)w, (unsigned long)h, max_side);
        goto done;
    }
    if ((unsigned long long)w * h > (unsigned long long)max_pixels) {
        st = sr_fail(err, SR_ERR_LIMIT, F, "image has %llu pixels; the limit is %ld pixels",
                          (unsigned long long)w * h, max_pixels);
        goto done;
    }
    int passes = 1, channels = 3, depth = 8;
    size_t rowbytes = 0;
    if (read_layout(png, info, &passes, &rowbytes, &channels, &depth) != 0) {
        st = sr_fail(err, SR_ERR_FORMAT, F, "not a readable PNG: %s", ctx.message);
        goto done;
    }
    if ((channels != 3 && channels != 4) || (depth != 8 && depth != 16) ||
        rowbytes < (size_t)w * channels * (depth / 8)) {
        st = sr_fail(err, SR_ERR_FORMAT, F, "unsupported PNG layout (%d channels of %d bits)", channels, depth);
        goto done;
    }
    int interlaced = passes > 1;
    size_t n_rows = interlaced ? h : 1;
    out = malloc((size_t)w * h * 3 * sizeof *out); /* w * h <= max_pixels: bounded */
    raw = malloc(n_rows * rowbytes);
    rows = malloc(n_rows * sizeof *rows);
    if (!out || !raw || !rows) {
        st = sr_fail(err, SR_ERR_MEMORY, F, "out of memory decoding a %lux%lu PNG", (unsigned long)w,
                          (unsigned long)h);
        goto done;
    }
    for (size_t j = 0; j < n_rows; j++) rows[j] = raw + j * rowbytes;
    if (read_pixels(png, rows, (int)h, interlaced, out, w, channels, depth) != 0) {
        st = sr_fail(err, SR_ERR_FORMAT, F, "corrupt PNG image data: %s", ctx.message);
        goto done;
    }
    *rgb = out;
    out = NULL;
    *width = (int)w;
    *height = (int)h;
done:
    png_destroy_read_struct(&png, &info, NULL);
    free(out);
    free(raw);
    free(rows);
    return st;
}

/* A file within the limits cannot be larger than its pixels stored raw
 * (8 bytes: 16-bit RGBA) plus a filter byte per row and 1 MiB of chunks. */
sr_status sr_png_read_file(const char *path, int max_side, long max_pixels, float **rgb, int *width,
                           int *height, sr_error *err) {
    const char *F = "sky.image";
    if (!path) return sr_fail(err, SR_ERR_INTERNAL, F, "no PNG file name");
    if (max_side <= 0 || max_pixels <= 0)
        return sr_fail(err, SR_ERR_INTERNAL, F, "image limits must be positive (max_side %d, max_pixels %ld)",
                            max_side, max_pixels);
    unsigned long long cap = 8ull * (unsigned long long)max_pixels + (unsigned long long)max_side + (1u << 20);
    if (cap > SIZE_MAX / 2) cap = SIZE_MAX / 2;
    FILE *f = fopen(path, "rb");
    if (!f) return sr_fail(err, SR_ERR_IO, F, "cannot open '%s': %s", path, strerror(errno));
    struct stat sb;
    if (fstat(fileno(f), &sb) != 0 || !S_ISREG(sb.st_mode)) {
        fclose(f);
        return sr_fail(err, SR_ERR_IO, F, "'%s' is not a regular file", path);
    }
    if ((unsigned long long)sb.st_size > cap) {
        fclose(f);
        return sr_fail(err, SR_ERR_LIMIT, F, "'%s' is %lld bytes; the limit for %ld pixels is %llu bytes",
                            path, (long long)sb.st_size, max_pixels, cap);
    }
    size_t size = (size_t)sb.st_size;
    uint8_t *buf = malloc(size ? size : 1);
    if (!buf) {
        fclose(f);
        return sr_fail(err, SR_ERR_MEMORY, F, "out of memory reading '%s' (%zu bytes)", path, size);
    }
    size_t got = fread(buf, 1, size, f);
    int bad = ferror(f) || got != size;
    fclose(f);
    if (bad) {
        free(buf);
        return sr_fail(err, SR_ERR_IO, F, "cannot read '%s': short read (%zu of %zu bytes)", path, got, size);
    }
    sr_status st = sr_png_decode_rgbf(buf, size, max_side, max_pixels, rgb, width, height, err);
    free(buf);
    return st;
}
