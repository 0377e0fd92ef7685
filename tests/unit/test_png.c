/* test_png.c — the format layer's PNG encoder/decoder and the Bright Star
 * Catalogue loader. Reference PNGs are written here with libpng itself; the
 * catalogue test reads Debian's xplanet file when it is installed. */
#include <png.h>
#include <zlib.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "check.h"
#include "symray_io.h"

#define PI 3.14159265358979323846
#define DEG (PI / 180.0)

/* Deterministic test pixels: every byte value appears. */
static uint8_t *test_pixels(int w, int h) {
    uint8_t *p = malloc((size_t)w * h * 3);
    uint32_t s = 12345;
    for (int i = 0; i < w * h * 3; i++) {
        s = s * 1664525u + 1013904223u;
        p[i] = (uint8_t)(i < 256 ? (uint32_t)i : s >> 24);
    }
    return p;
}

static int contains(const uint8_t *hay, size_t n, const void *needle, size_t m) {
    for (size_t i = 0; i + m <= n; i++)
        if (memcmp(hay + i, needle, m) == 0) return 1;
    return 0;
}

/* CRC-32 of PNG chunks (ISO 3309, as in the PNG spec's sample code). */
static uint32_t crc32_png(const uint8_t *p, size_t n) {
    uint32_t c = 0xffffffffu;
    for (size_t i = 0; i < n; i++) {
        c ^= p[i];
        for (int k = 0; k < 8; k++) c = c & 1 ? 0xedb88320u ^ (c >> 1) : c >> 1;
    }
    return c ^ 0xffffffffu;
}

static void put32(uint8_t *p, uint32_t v) {
    p[0] = (uint8_t)(v >> 24);
    p[1] = (uint8_t)(v >> 16);
    p[2] = (uint8_t)(v >> 8);
    p[3] = (uint8_t)v;
}

/* ------------------------------------------------- PNGs written by libpng */

typedef struct {
    uint8_t *p;
    size_t len, cap;
} membuf;

static void mem_write(png_structp png, png_bytep d, size_t n) {
    membuf *b = png_get_io_ptr(png);
    if (b->len + n > b->cap) {
        b->cap = 2 * (b->len + n);
        b->p = realloc(b->p, b->cap);
    }
    memcpy(b->p + b->len, d, n);
    b->len += n;
}

static void mem_flush(png_structp png) { (void)png; }

/* A PNG of the given colour type, depth and interlace from raw rows
 * (big-endian 16-bit samples), written with libpng's low-level API. */
static membuf write_reference_png_gamma(const uint8_t *raw, int w, int h, int color, int depth,
                                        int interlace, double gamma) {
    membuf b = {0};
    png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
    png_infop info = png_create_info_struct(png);
    int channels = color == PNG_COLOR_TYPE_RGB ? 3 : color == PNG_COLOR_TYPE_RGBA ? 4
                   : color == PNG_COLOR_TYPE_GRAY_ALPHA ? 2 : 1;
    size_t rowbytes = (size_t)w * channels * (depth / 8);
    png_bytep *rows = malloc((size_t)h * sizeof *rows);
    for (int j = 0; j < h; j++) rows[j] = (png_bytep)raw + j * rowbytes;
    if (setjmp(png_jmpbuf(png))) {
        free(b.p);
        b.p = NULL;
        b.len = 0;
    } else {
        png_set_write_fn(png, &b, mem_write, mem_flush);
        png_set_IHDR(png, info, w, h, depth, color, interlace, PNG_COMPRESSION_TYPE_DEFAULT,
                     PNG_FILTER_TYPE_DEFAULT);
        if (gamma > 0.0) png_set_gAMA(png, info, gamma);
        png_write_info(png, info);
        png_write_image(png, rows);
        png_write_end(png, info);
    }
    png_destroy_write_struct(&png, &info);
    free(rows);
    return b;
}

static membuf write_reference_png(const uint8_t *raw, int w, int h, int color, int depth,
                                  int interlace) {
    return write_reference_png_gamma(raw, w, h, color, depth, interlace, 0.0);
}

static sr_bytes encode_ok(const uint8_t *px, int w, int h, const char *scene) {
    sr_bytes out = {0};
    sr_error err = {0};
    sr_status st = sr_png_encode_rgb8(px, w, h, scene, &out, &err);
    CHECK(st == SR_OK);
    if (st != SR_OK) fprintf(stderr, "  encode: %s\n", err.message);
    return out;
}

/* ------------------------------------------------------------ encode/decode */

TEST(png_round_trip_is_exact_for_8_bit) {
    int w = 37, h = 23;
    uint8_t *px = test_pixels(w, h);
    sr_bytes png = encode_ok(px, w, h, NULL);
    float *rgb = NULL;
    int dw = 0, dh = 0;
    sr_error err;
    CHECK(sr_png_decode_rgbf(png.data, png.len, 4096, 1 << 24, &rgb, &dw, &dh, &err) == SR_OK);
    CHECK(dw == w && dh == h);
    int exact = rgb != NULL;
    for (int i = 0; rgb && i < w * h * 3; i++)
        if (rgb[i] != px[i] / 255.0f) exact = 0;
    CHECK(exact);
    free(rgb);
    free(png.data);
    free(px);
}

/* Pixels each of PNG's filters suits, row by row: noise (NONE), a
 * horizontal ramp (SUB), the row above plus one (UP). */
static uint8_t *mixed_pixels(int w, int h) {
    uint8_t *p = test_pixels(w, h);
    size_t n = (size_t)w * 3;
    for (int j = 1; j < h; j++) {
        uint8_t *row = p + (size_t)j * n;
        for (size_t i = 0; j % 3 && i < n; i++)
            row[i] = (uint8_t)(j % 3 == 1 ? i / 3 * 2 + (size_t)j : row[i - n] + 1u);
    }
    return p;
}

/* The image data of a PNG: its IDAT chunks' bytes joined (malloc'd). */
static uint8_t *idat_bytes(const sr_bytes *png, size_t *len, int *chunks) {
    uint8_t *out = malloc(png->len);
    *len = 0;
    *chunks = 0;
    for (size_t at = 8; at + 12 <= png->len;) {
        size_t n = (size_t)png->data[at] << 24 | (size_t)png->data[at + 1] << 16 | (size_t)png->data[at + 2] << 8 |
                   png->data[at + 3];
        if (memcmp(png->data + at + 4, "IDAT", 4) == 0) {
            memcpy(out + *len, png->data + at + 8, n);
            *len += n;
            ++*chunks;
        }
        at += 12 + n;
    }
    return out;
}

/* Decodes png and compares with the 8-bit pixels; the image data must be
 * one zlib stream that inflates to exactly its filtered rows (the adler32
 * checked), the filter types used are ORed into *filters (bit per type). */
static int decodes_exactly(const sr_bytes *png, const uint8_t *px, int w, int h, unsigned *filters) {
    float *rgb = NULL;
    int dw = 0, dh = 0, same = 0, chunks = 0;
    sr_error err;
    if (sr_png_decode_rgbf(png->data, png->len, 1 << 20, 1 << 24, &rgb, &dw, &dh, &err) == SR_OK && dw == w &&
        dh == h) {
        same = 1;
        for (size_t i = 0; i < (size_t)w * h * 3; i++)
            if (rgb[i] != px[i] / 255.0f) same = 0;
    }
    free(rgb);
    size_t zlen = 0, line = (size_t)w * 3 + 1, raw_len = line * (size_t)h;
    uint8_t *z = idat_bytes(png, &zlen, &chunks), *raw = malloc(raw_len + 1);
    uLongf got = (uLongf)raw_len + 1;
    if (uncompress(raw, &got, z, (uLong)zlen) != Z_OK || got != raw_len) same = 0;
    for (int j = 0; same && j < h; j++) *filters |= 1u << raw[(size_t)j * line];
    free(z);
    free(raw);
    return same;
}

TEST(png_decodes_to_its_pixels_for_odd_sizes_lines_and_columns_with_and_without_scene) {
    /* sizes that make one strip, several strips, strips of one row */
    static const int sizes[][2] = {{1, 1}, {37, 23}, {641, 359}, {1, 1}, {1, 70001}, {70001, 1}, {90001, 3},
                                   {3, 5}, {1919, 1081}};
    unsigned filters = 0;
    for (size_t k = 0; k < sizeof sizes / sizeof *sizes; k++) {
        int w = sizes[k][0], h = sizes[k][1];
        uint8_t *px = mixed_pixels(w, h);
        for (int with_scene = 0; with_scene < 2; with_scene++) {
            sr_bytes png = encode_ok(px, w, h, with_scene ? "{\"camera\":{\"fov\":60}}" : NULL);
            int ok = decodes_exactly(&png, px, w, h, &filters);
            CHECK(ok);
            if (!ok) fprintf(stderr, "  %dx%d, scene %d\n", w, h, with_scene);
            free(png.data);
        }
        free(px);
    }
    CHECK(filters == 7u); /* NONE, SUB and UP each chosen somewhere */
}

TEST(png_bytes_do_not_depend_on_the_thread_count) {
    int w = 1001, h = 777;
    uint8_t *px = mixed_pixels(w, h);
    sr_bytes one = encode_ok(px, w, h, "{}");
    size_t zlen = 0;
    int chunks = 0;
    free(idat_bytes(&one, &zlen, &chunks));
    CHECK(chunks > 2); /* the image spans several strips */
    for (int threads = 2; threads <= 5; threads++) {
        sr_bytes many = {0};
        sr_error err = {0};
        CHECK(sr_png_encode_rgb8_threads(px, w, h, "{}", threads, &many, &err) == SR_OK);
        CHECK(many.len == one.len && memcmp(many.data, one.data, one.len) == 0);
        free(many.data);
    }
    free(one.data);
    free(px);
}

typedef struct {
    const uint8_t *p;
    size_t len, pos;
} memreader;

static void mem_read(png_structp png, png_bytep d, size_t n) {
    memreader *r = png_get_io_ptr(png);
    if (n > r->len - r->pos) png_error(png, "truncated");
    memcpy(d, r->p + r->pos, n);
    r->pos += n;
}

/* Copies text chunk `key` (before IDAT) into out; 0 if found. */
static int read_text(const sr_bytes *png_bytes, const char *key, char *out, size_t cap) {
    memreader r = {png_bytes->data, png_bytes->len, 0};
    png_structp png = png_create_read_struct(PNG_LIBPNG_VER_STRING, NULL, NULL, NULL);
    png_infop info = png_create_info_struct(png);
    int found = -1;
    if (!setjmp(png_jmpbuf(png))) {
        png_set_read_fn(png, &r, mem_read);
        png_read_info(png, info);
        png_textp text = NULL;
        int n = png_get_text(png, info, &text, NULL);
        for (int i = 0; i < n; i++) {
            size_t len = strlen(text[i].text); /* iTXt keeps text_length 0 */
            if (strcmp(text[i].key, key) == 0 && len < cap) {
                memcpy(out, text[i].text, len + 1);
                found = 0;
            }
        }
    }
    png_destroy_read_struct(&png, &info, NULL);
    return found;
}

TEST(png_scene_and_software_text_read_back) {
    const char *scene = "{\"camera\":{\"fov\":60},\"rg\":1}";
    uint8_t *px = test_pixels(8, 4);
    sr_bytes out = encode_ok(px, 8, 4, scene);
    char got[256] = "";
    CHECK(read_text(&out, "symray:scene", got, sizeof got) == 0);
    CHECK(strcmp(got, scene) == 0);
    CHECK(read_text(&out, "Software", got, sizeof got) == 0);
    CHECK(strcmp(got, "symray " SYMRAY_VERSION) == 0);
    free(out.data);
    free(px);
}

TEST(png_without_scene_has_only_software_text) {
    uint8_t *px = test_pixels(8, 4);
    sr_bytes out = encode_ok(px, 8, 4, NULL);
    char got[256] = "";
    CHECK(read_text(&out, "symray:scene", got, sizeof got) != 0);
    CHECK(read_text(&out, "Software", got, sizeof got) == 0);
    free(out.data);
    free(px);
}

TEST(png_scene_text_is_a_plain_text_chunk) {
    const char *scene = "{\"sky\":{\"kind\":\"grid\"}}";
    uint8_t *px = test_pixels(4, 4);
    sr_bytes out = encode_ok(px, 4, 4, scene);
    char want[64];
    int n = snprintf(want, sizeof want, "tEXtsymray:scene%c%s", 0, scene);
    CHECK(contains(out.data, out.len, want, (size_t)n));
    free(out.data);
    free(px);
}

/* tEXt is Latin-1; a UTF-8 scene is stored as iTXt and reads back intact. */
TEST(png_non_ascii_scene_reads_back_intact) {
    const char *scene = "{\"sky\":{\"image\":\"M\xc3\xa9lo\"}}";
    uint8_t *px = test_pixels(4, 4);
    sr_bytes out = encode_ok(px, 4, 4, scene);
    char got[256] = "";
    CHECK(read_text(&out, "symray:scene", got, sizeof got) == 0);
    CHECK(strcmp(got, scene) == 0);
    CHECK(contains(out.data, out.len, "iTXtsymray:scene", 16));
    free(out.data);
    free(px);
}

TEST(png_same_input_gives_identical_bytes) {
    uint8_t *px = test_pixels(64, 48);
    sr_bytes a = encode_ok(px, 64, 48, "{\"a\":1}");
    sr_bytes b = encode_ok(px, 64, 48, "{\"a\":1}");
    CHECK(a.len == b.len && a.len > 0);
    CHECK(a.len == b.len && memcmp(a.data, b.data, a.len) == 0);
    CHECK(!contains(a.data, a.len, "tIME", 4));
    free(a.data);
    free(b.data);
    free(px);
}

TEST(png_encode_refuses_an_empty_image) {
    uint8_t px[3] = {0};
    sr_bytes out = {0};
    sr_error err;
    CHECK(sr_png_encode_rgb8(px, 0, 1, NULL, &out, &err) == SR_EINVAL);
    CHECK(sr_png_encode_rgb8(NULL, 1, 1, NULL, &out, &err) == SR_EINVAL);
    free(out.data);
}

/* A 4x4 PNG whose IHDR claims 100000 x 8 (CRC fixed): refusing it by size,
 * not as truncated data, shows the check runs before decoding. */
TEST(png_oversized_side_refused_before_decode_naming_the_limit) {
    uint8_t *px = test_pixels(4, 4);
    sr_bytes png = encode_ok(px, 4, 4, NULL);
    /* signature (8) | length (4) "IHDR" width height ... | CRC */
    CHECK(memcmp(png.data + 12, "IHDR", 4) == 0);
    put32(png.data + 16, 100000);
    put32(png.data + 20, 8);
    put32(png.data + 29, crc32_png(png.data + 12, 17));
    float *rgb = (float *)1;
    int w = -1, h = -1;
    sr_error err = {0};
    CHECK(sr_png_decode_rgbf(png.data, png.len, 4096, 1 << 24, &rgb, &w, &h, &err) == SR_EINVAL);
    CHECK(strstr(err.message, "4096") != NULL);
    CHECK(strstr(err.message, "100000") != NULL);
    CHECK(strcmp(err.field, "sky.image") == 0);
    CHECK(rgb == NULL);
    free(png.data);
    free(px);
}

TEST(png_too_many_pixels_refused_naming_the_limit) {
    uint8_t *px = test_pixels(100, 100);
    sr_bytes png = encode_ok(px, 100, 100, NULL);
    float *rgb = NULL;
    int w, h;
    sr_error err = {0};
    CHECK(sr_png_decode_rgbf(png.data, png.len, 4096, 5000, &rgb, &w, &h, &err) == SR_EINVAL);
    CHECK(strstr(err.message, "5000") != NULL);
    CHECK(rgb == NULL);
    free(png.data);
    free(px);
}

TEST(png_garbage_is_refused) {
    uint8_t junk[200];
    for (int i = 0; i < 200; i++) junk[i] = (uint8_t)(i * 37 + 11);
    float *rgb = NULL;
    int w, h;
    sr_error err = {0};
    CHECK(sr_png_decode_rgbf(junk, sizeof junk, 4096, 1 << 24, &rgb, &w, &h, &err) == SR_EINVAL);
    CHECK(err.message[0] != '\0');
    CHECK(sr_png_decode_rgbf(junk, 0, 4096, 1 << 24, &rgb, &w, &h, &err) == SR_EINVAL);
    CHECK(sr_png_decode_rgbf(NULL, 100, 4096, 1 << 24, &rgb, &w, &h, &err) == SR_EINVAL);
    CHECK(rgb == NULL);
}

TEST(png_truncated_file_is_refused) {
    uint8_t *px = test_pixels(64, 64);
    sr_bytes png = encode_ok(px, 64, 64, NULL);
    float *rgb = NULL;
    int w, h;
    sr_error err = {0};
    CHECK(sr_png_decode_rgbf(png.data, png.len / 2, 4096, 1 << 24, &rgb, &w, &h, &err) == SR_EINVAL);
    CHECK(rgb == NULL);
    png.data[png.len / 2] ^= 0x55; /* corrupt IDAT: CRC mismatch */
    CHECK(sr_png_decode_rgbf(png.data, png.len, 4096, 1 << 24, &rgb, &w, &h, &err) == SR_EINVAL);
    CHECK(rgb == NULL);
    free(png.data);
    free(px);
}

/* 16-bit samples come back as value / 65535: the file's own encoding. */
/* A hand-built 8-bit RGB PNG: its rows (filter 0, grey 0x40) deflated with
 * `extra` zero bytes after them, and an ancillary chunk of `note` bytes. */
static membuf hand_png(int w, int h, size_t extra, size_t note) {
    size_t raw_len = (size_t)h * (1 + 3 * (size_t)w) + extra;
    uint8_t *raw = calloc(raw_len, 1);
    for (int j = 0; j < h; j++) memset(raw + (size_t)j * (1 + 3 * w) + 1, 0x40, 3 * (size_t)w);
    uLongf zlen = compressBound((uLong)raw_len);
    uint8_t *z = malloc(zlen);
    compress2(z, &zlen, raw, (uLong)raw_len, 9);
    free(raw);
    membuf b = {.cap = 8 + 25 + (note + 12) + (zlen + 12) + 12};
    b.p = malloc(b.cap);
    static const uint8_t sig[8] = {0x89, 'P', 'N', 'G', '\r', '\n', 0x1a, '\n'};
    memcpy(b.p, sig, 8);
    b.len = 8;
    uint8_t ihdr[13] = {0};
    put32(ihdr, (uint32_t)w);
    put32(ihdr + 4, (uint32_t)h);
    ihdr[8] = 8;
    ihdr[9] = 2;
    const struct { const char *type; const uint8_t *data; size_t n; } chunks[] = {
        {"IHDR", ihdr, 13}, {"zzZz", NULL, note}, {"IDAT", z, zlen}, {"IEND", NULL, 0}};
    for (size_t c = 0; c < 4; c++) {
        if (c == 1 && note == 0) continue;
        uint8_t *at = b.p + b.len;
        put32(at, (uint32_t)chunks[c].n);
        memcpy(at + 4, chunks[c].type, 4);
        if (chunks[c].data) memcpy(at + 8, chunks[c].data, chunks[c].n);
        else memset(at + 8, 'x', chunks[c].n);
        put32(at + 8 + chunks[c].n, crc32_png(at + 4, 4 + chunks[c].n));
        b.len += 12 + chunks[c].n;
    }
    free(z);
    return b;
}

TEST(png_that_inflates_past_its_rows_is_refused_without_inflating_it_all) {
    membuf ok = hand_png(64, 32, 0, 0);
    float *rgb = NULL;
    int w, h;
    sr_error err;
    CHECK(sr_png_decode_rgbf(ok.p, ok.len, 4096, 1 << 24, &rgb, &w, &h, &err) == SR_OK && w == 64 && h == 32);
    CHECK(rgb && fabsf(rgb[0] - 0x40 / 255.0f) < 1e-6f);
    free(rgb);
    free(ok.p);
    /* 256 MiB of zeros behind 32 rows: a 250 KB file, more image data than
     * 64 x 32 pixels can ever need, refused on its size alone */
    membuf bomb = hand_png(64, 32, (size_t)256 << 20, 0);
    CHECK(bomb.len < 1u << 20);
    rgb = NULL;
    CHECK(sr_png_decode_rgbf(bomb.p, bomb.len, 4096, 1 << 24, &rgb, &w, &h, &err) == SR_EINVAL);
    CHECK(err.kind == SR_ERR_LIMIT && strstr(err.message, "more than its pixels can take") != NULL);
    CHECK(rgb == NULL);
    free(bomb.p);
    /* 4 MiB of zeros: small enough compressed to pass that, refused once
     * inflating passes the 32 rows' 6176 bytes */
    membuf small = hand_png(64, 32, (size_t)4 << 20, 0);
    CHECK(sr_png_decode_rgbf(small.p, small.len, 4096, 1 << 24, &rgb, &w, &h, &err) == SR_EINVAL);
    CHECK(err.kind == SR_ERR_FORMAT && strstr(err.message, "inflates beyond the 6176 bytes") != NULL);
    if (err.kind != SR_ERR_FORMAT) fprintf(stderr, "  got %s: %s\n", sr_error_kind_name(err.kind), err.message);
    free(small.p);
}

TEST(png_whose_metadata_dwarfs_its_pixels_is_refused) {
    membuf padded = hand_png(1, 1, 0, (size_t)2 << 20); /* a 1x1 image with 2 MiB of ancillary chunk */
    float *rgb = NULL;
    int w, h;
    sr_error err;
    CHECK(sr_png_decode_rgbf(padded.p, padded.len, 4096, 1 << 24, &rgb, &w, &h, &err) == SR_EINVAL);
    CHECK(err.kind == SR_ERR_LIMIT && strstr(err.message, "ancillary") != NULL);
    free(padded.p);
    membuf note = hand_png(1, 1, 0, 1000); /* a small comment is fine */
    CHECK(sr_png_decode_rgbf(note.p, note.len, 4096, 1 << 24, &rgb, &w, &h, &err) == SR_OK);
    free(rgb);
    free(note.p);
}

TEST(png_16_bit_decodes_to_its_own_values) {
    const uint16_t v[2 * 3 * 3] = {0, 65535, 32768, 1234, 4321, 60000, 1, 2, 3,
                                   65535, 0, 0, 0, 65535, 0, 0, 0, 65535};
    uint8_t raw[sizeof v];
    for (int i = 0; i < 18; i++) {
        raw[2 * i] = (uint8_t)(v[i] >> 8);
        raw[2 * i + 1] = (uint8_t)v[i];
    }
    membuf png = write_reference_png(raw, 3, 2, PNG_COLOR_TYPE_RGB, 16, PNG_INTERLACE_NONE);
    CHECK(png.p != NULL);
    float *rgb = NULL;
    int w = 0, h = 0;
    sr_error err = {0};
    CHECK(sr_png_decode_rgbf(png.p, png.len, 4096, 1 << 24, &rgb, &w, &h, &err) == SR_OK);
    CHECK(w == 3 && h == 2);
    for (int i = 0; rgb && i < 18; i++) CHECK_NEAR(rgb[i], v[i] / 65535.0, 1e-7);
    free(rgb);
    free(png.p);
}

/* A gAMA chunk (here: linear, 1.0) does not change the samples returned. */
TEST(png_gamma_chunk_does_not_change_samples) {
    const uint8_t raw[6] = {10, 128, 250, 0, 64, 255};
    membuf png = write_reference_png_gamma(raw, 2, 1, PNG_COLOR_TYPE_RGB, 8, PNG_INTERLACE_NONE, 1.0);
    float *rgb = NULL;
    int w, h;
    sr_error err;
    CHECK(sr_png_decode_rgbf(png.p, png.len, 4096, 1 << 24, &rgb, &w, &h, &err) == SR_OK);
    for (int i = 0; rgb && i < 6; i++) CHECK(rgb[i] == raw[i] / 255.0f);
    free(rgb);
    free(png.p);
}

TEST(png_gray_expands_to_equal_rgb) {
    const uint8_t raw[4] = {0, 85, 170, 255};
    membuf png = write_reference_png(raw, 2, 2, PNG_COLOR_TYPE_GRAY, 8, PNG_INTERLACE_NONE);
    float *rgb = NULL;
    int w, h;
    sr_error err;
    CHECK(sr_png_decode_rgbf(png.p, png.len, 4096, 1 << 24, &rgb, &w, &h, &err) == SR_OK);
    for (int i = 0; rgb && i < 4; i++)
        for (int k = 0; k < 3; k++) CHECK(rgb[i * 3 + k] == raw[i] / 255.0f);
    free(rgb);
    free(png.p);
}

/* Alpha is composited on black in the file's encoding: rgb * a. */
TEST(png_alpha_is_composited_on_black) {
    const uint8_t raw[2 * 4] = {200, 100, 50, 255, 200, 100, 50, 0};
    membuf png = write_reference_png(raw, 2, 1, PNG_COLOR_TYPE_RGBA, 8, PNG_INTERLACE_NONE);
    float *rgb = NULL;
    int w, h;
    sr_error err;
    CHECK(sr_png_decode_rgbf(png.p, png.len, 4096, 1 << 24, &rgb, &w, &h, &err) == SR_OK);
    if (rgb) {
        CHECK_NEAR(rgb[0], 200 / 255.0, 1e-7);
        CHECK_NEAR(rgb[2], 50 / 255.0, 1e-7);
        CHECK(rgb[3] == 0.0f && rgb[4] == 0.0f && rgb[5] == 0.0f);
    }
    free(rgb);
    free(png.p);
}

TEST(png_interlaced_decodes_like_plain) {
    int w = 19, h = 13;
    uint8_t *px = test_pixels(w, h);
    membuf png = write_reference_png(px, w, h, PNG_COLOR_TYPE_RGB, 8, PNG_INTERLACE_ADAM7);
    float *rgb = NULL;
    int dw, dh;
    sr_error err;
    CHECK(sr_png_decode_rgbf(png.p, png.len, 4096, 1 << 24, &rgb, &dw, &dh, &err) == SR_OK);
    int exact = rgb != NULL && dw == w && dh == h;
    for (int i = 0; exact && i < w * h * 3; i++)
        if (rgb[i] != px[i] / 255.0f) exact = 0;
    CHECK(exact);
    free(rgb);
    free(png.p);
    free(px);
}

TEST(png_read_file_round_trips_and_names_a_missing_file) {
    char path[] = "/tmp/symray_test_png_XXXXXX";
    int fd = mkstemp(path);
    CHECK(fd >= 0);
    uint8_t *px = test_pixels(5, 3);
    sr_bytes png = encode_ok(px, 5, 3, NULL);
    CHECK(write(fd, png.data, png.len) == (ssize_t)png.len);
    close(fd);
    float *rgb = NULL;
    int w, h;
    sr_error err = {0};
    CHECK(sr_png_read_file(path, 4096, 1 << 24, &rgb, &w, &h, &err) == SR_OK);
    CHECK(w == 5 && h == 3 && rgb && rgb[7] == px[7] / 255.0f);
    free(rgb);
    rgb = NULL;
    unlink(path);
    CHECK(sr_png_read_file(path, 4096, 1 << 24, &rgb, &w, &h, &err) == SR_EIO);
    CHECK(strstr(err.message, path) != NULL);
    CHECK(rgb == NULL);
    free(png.data);
    free(px);
}

/* ----------------------------------------------------------- catalogue */

TEST(bsc_loads_debian_catalogue_with_sirius) {
    if (access(SR_BSC_DEFAULT_PATH, R_OK) != 0) {
        printf("note: %s not installed (Debian package xplanet); skipped\n", SR_BSC_DEFAULT_PATH);
        return;
    }
    sr_star *stars = NULL;
    size_t n = 0;
    sr_error err = {0};
    CHECK(sr_bsc_load(SR_BSC_DEFAULT_PATH, &stars, &n, &err) == SR_OK);
    CHECK(n > 5000);
    /* Sirius, alpha CMa: RA 101.29 deg (6h45m), Dec -16.72 deg, V = -1.46. */
    int found = 0;
    for (size_t i = 0; i < n; i++) {
        if (fabs(stars[i].theta - (90.0 + 16.72) * DEG) < 0.05 * DEG &&
            fabs(stars[i].phi - 101.29 * DEG) < 0.05 * DEG && fabs(stars[i].magnitude + 1.46) < 0.02)
            found = 1;
    }
    CHECK(found);
    int in_range = 1;
    for (size_t i = 0; i < n; i++)
        if (!(stars[i].theta >= 0 && stars[i].theta <= PI && stars[i].phi >= 0 && stars[i].phi < 2 * PI))
            in_range = 0;
    CHECK(in_range);
    free(stars);
}

TEST(bsc_missing_file_names_path_and_package) {
    sr_star *stars = (sr_star *)1;
    size_t n = 7;
    sr_error err = {0};
    CHECK(sr_bsc_load("/nonexistent/stars/BSC", &stars, &n, &err) == SR_EIO);
    CHECK(strstr(err.message, "/nonexistent/stars/BSC") != NULL);
    CHECK(strstr(err.message, "xplanet") != NULL);
    CHECK(stars == NULL && n == 0);
}

static void write_text_file(const char *path, const char *line, long repeat) {
    FILE *f = fopen(path, "w");
    for (long i = 0; f && i < repeat; i++) fputs(line, f);
    if (f) fclose(f);
}

TEST(bsc_refuses_a_file_too_long_to_be_the_catalogue) {
    char path[] = "/tmp/symray_test_bsc_XXXXXX";
    int fd = mkstemp(path);
    close(fd);
    write_text_file(path, " 10.0  1.0  5.0\n", 100001);
    sr_star *stars = NULL;
    size_t n = 0;
    sr_error err = {0};
    CHECK(sr_bsc_load(path, &stars, &n, &err) != SR_OK);
    CHECK(strstr(err.message, "100000") != NULL);
    CHECK(stars == NULL && n == 0);
    unlink(path);
}

TEST(bsc_reports_a_malformed_line_by_number) {
    char path[] = "/tmp/symray_test_bsc_XXXXXX";
    int fd = mkstemp(path);
    close(fd);
    FILE *f = fopen(path, "w");
    fputs("# comment\n\n-16.7161  6.7525 -1.46 \"  9Alp CMa\" 2491\nnot a star\n", f);
    fclose(f);
    sr_star *stars = NULL;
    size_t n = 0;
    sr_error err = {0};
    CHECK(sr_bsc_load(path, &stars, &n, &err) == SR_EIO);
    CHECK(strstr(err.message, ":4:") != NULL);
    CHECK(stars == NULL);
    unlink(path);
}

/* RA is in hours: 6.7525 h is 101.2875 deg; theta = 90 - Dec. */
TEST(bsc_reads_ra_in_hours_and_dec_as_latitude) {
    char path[] = "/tmp/symray_test_bsc_XXXXXX";
    int fd = mkstemp(path);
    close(fd);
    write_text_file(path, "-16.7161  6.7525 -1.46 \"  9Alp CMa\" 2491  48915 151881\n", 1);
    sr_star *stars = NULL;
    size_t n = 0;
    sr_error err;
    CHECK(sr_bsc_load(path, &stars, &n, &err) == SR_OK);
    CHECK(n == 1);
    if (n == 1) {
        CHECK_NEAR(stars[0].phi, 101.2875 * DEG, 1e-12);
        CHECK_NEAR(stars[0].theta, 106.7161 * DEG, 1e-12);
        CHECK_NEAR(stars[0].magnitude, -1.46, 1e-6);
    }
    free(stars);
    unlink(path);
}

int main(void) {
    RUN(png_round_trip_is_exact_for_8_bit);
    RUN(png_decodes_to_its_pixels_for_odd_sizes_lines_and_columns_with_and_without_scene);
    RUN(png_bytes_do_not_depend_on_the_thread_count);
    RUN(png_scene_and_software_text_read_back);
    RUN(png_without_scene_has_only_software_text);
    RUN(png_scene_text_is_a_plain_text_chunk);
    RUN(png_non_ascii_scene_reads_back_intact);
    RUN(png_same_input_gives_identical_bytes);
    RUN(png_encode_refuses_an_empty_image);
    RUN(png_oversized_side_refused_before_decode_naming_the_limit);
    RUN(png_too_many_pixels_refused_naming_the_limit);
    RUN(png_garbage_is_refused);
    RUN(png_truncated_file_is_refused);
    RUN(png_that_inflates_past_its_rows_is_refused_without_inflating_it_all);
    RUN(png_whose_metadata_dwarfs_its_pixels_is_refused);
    RUN(png_16_bit_decodes_to_its_own_values);
    RUN(png_gamma_chunk_does_not_change_samples);
    RUN(png_gray_expands_to_equal_rgb);
    RUN(png_alpha_is_composited_on_black);
    RUN(png_interlaced_decodes_like_plain);
    RUN(png_read_file_round_trips_and_names_a_missing_file);
    RUN(bsc_loads_debian_catalogue_with_sirius);
    RUN(bsc_missing_file_names_path_and_package);
    RUN(bsc_refuses_a_file_too_long_to_be_the_catalogue);
    RUN(bsc_reports_a_malformed_line_by_number);
    RUN(bsc_reads_ra_in_hours_and_dec_as_latitude);
    return CHECK_EXIT();
}
