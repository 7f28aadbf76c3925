/* container.c: the checks behind radm_parse() and radm_validate().
 *
 * One checker serves both: it reports each problem through problem(); in
 * parse mode the first problem stops it, in validate mode it goes on, and a
 * structure found broken makes the checks that depend on it skip rather than
 * guess. Every size read from the file is compared with the bytes present by
 * subtraction (never by an addition that could wrap) before it is used. */
#include "radm/container.h"

#include "radm/bc1.h"
#include "alloc.h"
#include "layout.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

const uint8_t radm_magic[RADM_MAGIC_SIZE] = {0x89, 'R', 'A', 'D', 'M', 0x0D, 0x0A, 0x1A};

/* ---- the problem table ---------------------------------------------------- */

typedef struct problem_row {
    radm_result code;
    const char *name;
    const char *spec;
} problem_row;

static const problem_row problem_table[RADM_PROBLEM_MAX_ENUM] = {
    [RADM_PROBLEM_NONE] = {RADM_OK, "none", ""},
    [RADM_PROBLEM_FILE_TOO_SMALL] = {RADM_ERROR_TRUNCATED, "file-too-small", "3"},
    [RADM_PROBLEM_BAD_MAGIC] = {RADM_ERROR_BAD_MAGIC, "bad-magic", "3"},
    [RADM_PROBLEM_VERSION] = {RADM_ERROR_UNSUPPORTED_VERSION, "version", "3"},
    [RADM_PROBLEM_HEADER_RESERVED] = {RADM_ERROR_MALFORMED, "header-reserved", "3"},
    [RADM_PROBLEM_HEADER_CRC] = {RADM_ERROR_CHECKSUM, "header-crc", "3"},
    [RADM_PROBLEM_FILE_SIZE] = {RADM_ERROR_TRUNCATED, "file-size", "3"},
    [RADM_PROBLEM_TRAILING_DATA] = {RADM_ERROR_MALFORMED, "trailing-data", "2"},
    [RADM_PROBLEM_SECTION_COUNT] = {RADM_ERROR_MALFORMED, "section-count", "3"},
    [RADM_PROBLEM_DIRECTORY_RANGE] = {RADM_ERROR_TRUNCATED, "directory-range", "4.2"},
    [RADM_PROBLEM_DIRECTORY_CRC] = {RADM_ERROR_CHECKSUM, "directory-crc", "4.3"},
    [RADM_PROBLEM_SECTION_RESERVED] = {RADM_ERROR_MALFORMED, "section-reserved", "4.1"},
    [RADM_PROBLEM_SECTION_ALIGN] = {RADM_ERROR_MALFORMED, "section-align", "4.2"},
    [RADM_PROBLEM_SECTION_RANGE] = {RADM_ERROR_TRUNCATED, "section-range", "4.2"},
    [RADM_PROBLEM_SECTION_ORDER] = {RADM_ERROR_MALFORMED, "section-overlap", "4.2"},
    [RADM_PROBLEM_SECTION_DUPLICATE] = {RADM_ERROR_MALFORMED, "section-duplicate", "4.4"},
    [RADM_PROBLEM_SECTION_FLAGS] = {RADM_ERROR_MALFORMED, "section-flags", "4.4"},
    [RADM_PROBLEM_UNKNOWN_REQUIRED] = {RADM_ERROR_UNSUPPORTED, "unknown-required-section", "4.4"},
    [RADM_PROBLEM_SECTION_MISSING] = {RADM_ERROR_MALFORMED, "section-missing", "4.4"},
    [RADM_PROBLEM_SECTION_CRC] = {RADM_ERROR_CHECKSUM, "section-crc", "4.3"},
    [RADM_PROBLEM_PADDING] = {RADM_ERROR_MALFORMED, "padding", "2"},
    [RADM_PROBLEM_META_SIZE] = {RADM_ERROR_MALFORMED, "meta-size", "5"},
    [RADM_PROBLEM_META_FIELD] = {RADM_ERROR_MALFORMED, "meta-field", "5"},
    [RADM_PROBLEM_META_NOT_FINITE] = {RADM_ERROR_NOT_FINITE, "meta-not-finite", "5"},
    [RADM_PROBLEM_PTCH_SIZE] = {RADM_ERROR_INCONSISTENT, "patch-list-size", "6.1"},
    [RADM_PROBLEM_PTCH_FIELD] = {RADM_ERROR_MALFORMED, "patch-field", "6.1"},
    [RADM_PROBLEM_PTCH_NOT_FINITE] = {RADM_ERROR_NOT_FINITE, "patch-not-finite", "6.1"},
    [RADM_PROBLEM_PTCH_ORDER] = {RADM_ERROR_MALFORMED, "patch-order", "6.2"},
    [RADM_PROBLEM_PTCH_MATRIX_COUNT] = {RADM_ERROR_INCONSISTENT, "patch-matrix-count", "6.1"},
    [RADM_PROBLEM_PERM_SIZE] = {RADM_ERROR_INCONSISTENT, "permutation-size", "7"},
    [RADM_PROBLEM_PERM_VALUE] = {RADM_ERROR_INCONSISTENT, "permutation-not-bijection", "7"},
    [RADM_PROBLEM_TDIR_SIZE] = {RADM_ERROR_INCONSISTENT, "tile-directory-size", "8.3"},
    [RADM_PROBLEM_TDIR_ENTRY] = {RADM_ERROR_MALFORMED, "tile-entry", "8.3"},
    [RADM_PROBLEM_DENS_LAYOUT] = {RADM_ERROR_MALFORMED, "dense-layout", "8.4"},
    [RADM_PROBLEM_DENS_PADDING] = {RADM_ERROR_MALFORMED, "dense-padding-texels", "8.1"},
    [RADM_PROBLEM_SPRS_SIZE] = {RADM_ERROR_INCONSISTENT, "sparse-size", "10"},
    [RADM_PROBLEM_SPRS_ROWS] = {RADM_ERROR_MALFORMED, "sparse-rows", "10"},
    [RADM_PROBLEM_SPRS_COLS] = {RADM_ERROR_MALFORMED, "sparse-columns", "10"},
    [RADM_PROBLEM_SPRS_VALUE] = {RADM_ERROR_NOT_FINITE, "sparse-value", "10"},
    [RADM_PROBLEM_EMIT_SIZE] = {RADM_ERROR_INCONSISTENT, "emitter-size", "11"},
    [RADM_PROBLEM_EMIT_INDEX] = {RADM_ERROR_INCONSISTENT, "emitter-index", "11"},
    [RADM_PROBLEM_EMIT_VALUE] = {RADM_ERROR_MALFORMED, "emitter-value", "11"},
    [RADM_PROBLEM_PROV_FIELD] = {RADM_ERROR_MALFORMED, "provenance", "12.1"},
    [RADM_PROBLEM_STAT_FIELD] = {RADM_ERROR_MALFORMED, "statistics", "12.2"},
    [RADM_PROBLEM_RCVR_SIZE] = {RADM_ERROR_INCONSISTENT, "receiver-size", "11a"},
    [RADM_PROBLEM_RCVR_SLOT] = {RADM_ERROR_INCONSISTENT, "receiver-slot", "11a"},
    [RADM_PROBLEM_RCVR_ENTRY] = {RADM_ERROR_MALFORMED, "receiver-entry", "11a"},
    [RADM_PROBLEM_TOO_MANY] = {RADM_ERROR_MALFORMED, "too-many-problems", ""},
    [RADM_PROBLEM_PTCH_PART] = {RADM_ERROR_MALFORMED, "patch-part", "6.2"},
    [RADM_PROBLEM_PTCH_POINT] = {RADM_ERROR_MALFORMED, "patch-point", "6.1"},
    [RADM_PROBLEM_PTCH_AREA] = {RADM_ERROR_MALFORMED, "patch-area", "6.1"},
    [RADM_PROBLEM_MEMORY_ALIGN] = {RADM_ERROR_INVALID_ARGUMENT, "memory-align", "2"},
};

const char *radm_problem_name(radm_problem_id id)
{
    if ((unsigned)id >= RADM_PROBLEM_MAX_ENUM) return "unknown";
    return problem_table[id].name;
}

const char *radm_problem_spec(radm_problem_id id)
{
    if ((unsigned)id >= RADM_PROBLEM_MAX_ENUM) return "";
    return problem_table[id].spec;
}

/* ---- little helpers ---------------------------------------------------------- */

static uint32_t rd32(const uint8_t *p)
{
    return (uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24);
}

static uint64_t rd64(const uint8_t *p) { return (uint64_t)rd32(p) | ((uint64_t)rd32(p + 4) << 32); }

static float rdf32(const uint8_t *p)
{
    uint32_t u = rd32(p);
    float f;
    memcpy(&f, &u, sizeof f);
    return f;
}

static int host_is_little_endian(void)
{
    const uint16_t one = 1;
    uint8_t b;
    memcpy(&b, &one, 1);
    return b == 1;
}

/* Slicing-by-8 (8 bytes per step, about 5x the bytewise loop): the CRC is
 * the one per-byte cost of parsing a file. The tables are constants made by:
 *   T0[i] = bitwise CRC of byte i; Tk[i] = (Tk-1[i] >> 8) ^ T0[Tk-1[i] & 0xFF]. */
#include "crc32_tables.h"

uint32_t radm_crc32(uint32_t crc, const void *data, size_t size)
{
    const uint8_t *p = data;
    crc = ~crc;
    while (size >= 8) {
        uint32_t lo = crc ^ ((uint32_t)p[0] | ((uint32_t)p[1] << 8) | ((uint32_t)p[2] << 16) | ((uint32_t)p[3] << 24));
        uint32_t hi = (uint32_t)p[4] | ((uint32_t)p[5] << 8) | ((uint32_t)p[6] << 16) | ((uint32_t)p[7] << 24);
        crc = crc32_tables[7][lo & 0xFF] ^ crc32_tables[6][(lo >> 8) & 0xFF] ^ crc32_tables[5][(lo >> 16) & 0xFF] ^
              crc32_tables[4][lo >> 24] ^ crc32_tables[3][hi & 0xFF] ^ crc32_tables[2][(hi >> 8) & 0xFF] ^
              crc32_tables[1][(hi >> 16) & 0xFF] ^ crc32_tables[0][hi >> 24];
        p += 8;
        size -= 8;
    }
    while (size--) crc = crc32_tables[0][(crc ^ *p++) & 0xFF] ^ (crc >> 8);
    return ~crc;
}

const char *radm_fourcc_string(uint32_t type, char buf[5])
{
    for (int i = 0; i < 4; i++) {
        unsigned char ch = (unsigned char)(type >> (8 * i));
        buf[i] = (ch >= 0x20 && ch < 0x7F) ? (char)ch : '?';
    }
    buf[4] = '\0';
    return buf;
}

uint32_t radm_tiles_per_edge(uint32_t matrix_size, uint32_t tile_size)
{
    if (matrix_size == 0 || tile_size == 0) return 0;
    uint64_t mp = ((uint64_t)matrix_size + 3) & ~(uint64_t)3;
    return (uint32_t)((mp + tile_size - 1) / tile_size);
}

/* ---- the checker ----------------------------------------------------------- */

#define MAX_PROBLEMS 1000u

typedef struct checker {
    const uint8_t *d;
    uint64_t size;
    radm_asset *a;
    radm_problem_callback cb;
    void *user;
    size_t count;
    int stop_first;
    int stopped;
    radm_error *err;
    const radm_allocator *al; /* the parse's one allocation (NULL: malloc) */
    /* Types whose directory entry was refused: not reported missing again. */
    uint32_t broken_types[RADM_MAX_SECTIONS];
    uint32_t broken_count;
} checker;

/* Reports one problem. Returns 1 when the checker must stop now. */
static int problem(checker *c, radm_problem_id id, const char *where, uint64_t offset, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 5, 6)))
#endif
    ;

static int problem(checker *c, radm_problem_id id, const char *where, uint64_t offset, const char *fmt, ...)
{
    if (c->stopped) return 1;
    char msg[256];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(msg, sizeof msg, fmt, ap);
    va_end(ap);
    if (c->count >= MAX_PROBLEMS) {
        radm_problem p = {RADM_PROBLEM_TOO_MANY,
                          problem_table[RADM_PROBLEM_TOO_MANY].code,
                          problem_table[RADM_PROBLEM_TOO_MANY].name,
                          "",
                          "file",
                          UINT64_MAX,
                          "more problems not listed"};
        if (c->cb) c->cb(c->user, &p);
        c->count++;
        c->stopped = 1;
        return 1;
    }
    c->count++;
    radm_problem p = {id, problem_table[id].code, problem_table[id].name, problem_table[id].spec, where, offset, msg};
    if (c->cb) c->cb(c->user, &p);
    if (c->stop_first) {
        char w[64];
        snprintf(w, sizeof w, "%s (spec %s)", where, problem_table[id].spec);
        radm_error_set(c->err, problem_table[id].code, NULL, w, offset, "%s", msg);
        c->stopped = 1;
        return 1;
    }
    return 0;
}

#define REPORT(c, ...)                           \
    do {                                         \
        if (problem((c), __VA_ARGS__)) return 0; \
    } while (0)

static int is_finite_f(float f) { return isfinite(f) != 0; }

/* Section lookup among the directory entries already read. */
static const radm_section_info *section_of(const radm_asset *a, uint32_t type)
{
    for (uint32_t i = 0; i < a->section_count; i++)
        if (a->sections[i].type == type) return &a->sections[i];
    return NULL;
}

const radm_section_info *radm_find_section(const radm_asset *asset, uint32_t type)
{
    return asset ? section_of(asset, type) : NULL;
}

static int all_zero(const uint8_t *p, uint64_t n, uint64_t *first_nonzero)
{
    for (uint64_t i = 0; i < n; i++)
        if (p[i]) {
            *first_nonzero = i;
            return 0;
        }
    return 1;
}

typedef struct known_section {
    uint32_t type;
    uint32_t flags; /* the only valid directory flags */
} known_section;

static const known_section known_sections[] = {
    {RADM_SECTION_META, 1}, {RADM_SECTION_PTCH, 1}, {RADM_SECTION_PERM, 1}, {RADM_SECTION_TDIR, 1},
    {RADM_SECTION_DENS, 1}, {RADM_SECTION_SPRS, 1}, {RADM_SECTION_EMIT, 1}, {RADM_SECTION_PROV, 0},
    {RADM_SECTION_STAT, 0}, {RADM_SECTION_RCVR, 0},
};

static const known_section *known_of(uint32_t type)
{
    for (size_t i = 0; i < sizeof known_sections / sizeof known_sections[0]; i++)
        if (known_sections[i].type == type) return &known_sections[i];
    return NULL;
}

/* Header [3]. Returns 0 when the checker must stop or nothing after the
 * header can be trusted. */
static int check_header(checker *c)
{
    const uint8_t *d = c->d;
    radm_asset *a = c->a;
    if (c->size < RADM_HEADER_SIZE) {
        problem(c, RADM_PROBLEM_FILE_TOO_SMALL, "header", 0, "file has %llu bytes, the header alone needs %u",
                (unsigned long long)c->size, RADM_HEADER_SIZE);
        return 0;
    }
    if (memcmp(d, radm_magic, RADM_MAGIC_SIZE) != 0) {
        problem(c, RADM_PROBLEM_BAD_MAGIC, "header", 0, "magic bytes do not match a .radm file");
        return 0;
    }
    a->version = rd32(d + RADM_HDR(version));
    if (a->version != RADM_FORMAT_VERSION) {
        problem(c, RADM_PROBLEM_VERSION, "header", RADM_HDR(version), "version %u, this reader knows version %u",
                a->version, RADM_FORMAT_VERSION);
        return 0;
    }
    uint32_t header_crc = radm_crc32(0, d, RADM_HDR(header_crc));
    if (header_crc != rd32(d + RADM_HDR(header_crc)))
        REPORT(c, RADM_PROBLEM_HEADER_CRC, "header", RADM_HDR(header_crc),
               "header CRC-32 is %08x, bytes 0..59 give %08x", rd32(d + RADM_HDR(header_crc)), header_crc);
    if (rd32(d + RADM_HDR(flags)) != 0)
        REPORT(c, RADM_PROBLEM_HEADER_RESERVED, "header", RADM_HDR(flags), "flags %08x: no flags are defined in v1",
               rd32(d + RADM_HDR(flags)));
    if (rd32(d + RADM_HDR(reserved0)) != 0)
        REPORT(c, RADM_PROBLEM_HEADER_RESERVED, "header", RADM_HDR(reserved0), "reserved field is not zero");
    uint64_t nz;
    if (!all_zero(d + RADM_HDR(reserved1), 16, &nz))
        REPORT(c, RADM_PROBLEM_HEADER_RESERVED, "header", RADM_HDR(reserved1) + nz, "reserved bytes are not zero");
    uint64_t file_size = rd64(d + RADM_HDR(file_size));
    if (file_size > c->size)
        REPORT(c, RADM_PROBLEM_FILE_SIZE, "header", RADM_HDR(file_size),
               "header says the file has %llu bytes, only %llu are present (truncated)", (unsigned long long)file_size,
               (unsigned long long)c->size);
    else if (file_size < c->size)
        REPORT(c, RADM_PROBLEM_TRAILING_DATA, "header", RADM_HDR(file_size),
               "header says the file has %llu bytes, %llu are present", (unsigned long long)file_size,
               (unsigned long long)c->size);
    return 1;
}

/* The directory as a whole [3, 4.2, 4.3]: its count, its place inside the
 * file, its CRC, the padding before it. Returns 0 when the checker must stop
 * or the directory cannot be read; else *count and *dir_off locate it. */
static int check_directory(checker *c, uint32_t *count, uint64_t *dir_off)
{
    const uint8_t *d = c->d;
    *count = rd32(d + RADM_HDR(section_count));
    if (*count > RADM_MAX_SECTIONS) {
        problem(c, RADM_PROBLEM_SECTION_COUNT, "header", RADM_HDR(section_count), "%u sections, at most %u allowed",
                *count, RADM_MAX_SECTIONS);
        return 0;
    }
    *dir_off = rd64(d + RADM_HDR(directory_offset));
    uint64_t dir_size = (uint64_t)*count * RADM_DIR_ENTRY_SIZE;
    if (*dir_off % RADM_ALIGN != 0 || *dir_off < RADM_HEADER_SIZE) {
        problem(c, RADM_PROBLEM_DIRECTORY_RANGE, "header", RADM_HDR(directory_offset),
                "directory offset %llu is not a multiple of 64 after the header", (unsigned long long)*dir_off);
        return 0;
    }
    if (*dir_off > c->size || dir_size > c->size - *dir_off) {
        problem(c, RADM_PROBLEM_DIRECTORY_RANGE, "header", RADM_HDR(directory_offset),
                "directory [%llu, +%llu) runs past the end of the file (%llu bytes)", (unsigned long long)*dir_off,
                (unsigned long long)dir_size, (unsigned long long)c->size);
        return 0;
    }
    uint32_t dir_crc = radm_crc32(0, d + *dir_off, (size_t)dir_size);
    if (dir_crc != rd32(d + RADM_HDR(directory_crc)))
        REPORT(c, RADM_PROBLEM_DIRECTORY_CRC, "directory", *dir_off, "directory CRC-32 is %08x, its bytes give %08x",
               rd32(d + RADM_HDR(directory_crc)), dir_crc);
    uint64_t nz;
    if (!all_zero(d + RADM_HEADER_SIZE, *dir_off - RADM_HEADER_SIZE, &nz))
        REPORT(c, RADM_PROBLEM_PADDING, "padding", RADM_HEADER_SIZE + nz, "padding byte is not zero");
    return 1;
}

/* An entry whose range was refused: its type is not reported missing again,
 * and the layout's end is not checked. Returns 1: the checker goes on. */
static int refuse_entry(checker *c, uint32_t type, int *ok)
{
    *ok = 0;
    c->broken_types[c->broken_count++] = type;
    return 1;
}

/* A placed entry's type [4.4] and payload CRC [4.3]; it joins c->a->sections
 * unless it repeats a known type. Returns 0 when the checker must stop. */
static int check_entry_type(checker *c, const radm_section_info *s, const char *where, const char *name, uint64_t eoff)
{
    radm_asset *a = c->a;
    const known_section *k = known_of(s->type);
    if (k) {
        if (section_of(a, s->type)) {
            REPORT(c, RADM_PROBLEM_SECTION_DUPLICATE, where, eoff, "a second %s section", name);
            return 1;
        }
        if (s->flags != k->flags)
            REPORT(c, RADM_PROBLEM_SECTION_FLAGS, where, eoff + RADM_DIR(flags), "%s must have flags %u, has %u", name,
                   k->flags, s->flags);
    } else if (s->flags & RADM_SECTION_FLAG_REQUIRED) {
        REPORT(c, RADM_PROBLEM_UNKNOWN_REQUIRED, where, eoff,
               "unknown section %s is marked required: this reader cannot use the file", name);
    }
    uint32_t crc = radm_crc32(0, s->data, (size_t)s->size);
    if (crc != s->crc) {
        char w2[32];
        snprintf(w2, sizeof w2, "section %s", name);
        REPORT(c, RADM_PROBLEM_SECTION_CRC, w2, s->offset,
               "payload CRC-32 is %08x in the directory, the bytes give %08x", s->crc, crc);
    }
    a->sections[a->section_count++] = *s;
    return 1;
}

/* Directory entry i [4.1, 4.2]: its reserved fields and its payload's range,
 * which must come after *prev_end. Returns 0 when the checker must stop. */
static int check_entry(checker *c, uint64_t dir_off, uint32_t i, uint64_t *prev_end, int *ok)
{
    const uint8_t *d = c->d;
    const uint8_t *e = d + dir_off + (uint64_t)i * RADM_DIR_ENTRY_SIZE;
    uint64_t eoff = dir_off + (uint64_t)i * RADM_DIR_ENTRY_SIZE;
    radm_section_info s;
    s.type = rd32(e + RADM_DIR(type));
    s.flags = rd32(e + RADM_DIR(flags));
    s.offset = rd64(e + RADM_DIR(offset));
    s.size = rd64(e + RADM_DIR(size));
    s.crc = rd32(e + RADM_DIR(crc));
    s.data = NULL;
    char name[5], where[32];
    snprintf(where, sizeof where, "directory entry %u (%s)", i, radm_fourcc_string(s.type, name));
    if (rd32(e + RADM_DIR(reserved)) != 0)
        REPORT(c, RADM_PROBLEM_SECTION_RESERVED, where, eoff + RADM_DIR(reserved), "reserved field is not zero");
    if (s.flags & ~RADM_SECTION_FLAG_REQUIRED)
        REPORT(c, RADM_PROBLEM_SECTION_RESERVED, where, eoff + RADM_DIR(flags),
               "flags %08x: only bit 0 (required) is defined", s.flags);
    if (s.offset % RADM_ALIGN != 0) {
        REPORT(c, RADM_PROBLEM_SECTION_ALIGN, where, eoff + RADM_DIR(offset),
               "payload offset %llu is not a multiple of 64", (unsigned long long)s.offset);
        return refuse_entry(c, s.type, ok);
    }
    if (s.offset > c->size || s.size > c->size - s.offset) {
        REPORT(c, RADM_PROBLEM_SECTION_RANGE, where, eoff + RADM_DIR(offset),
               "payload [%llu, +%llu) runs past the end of the file (%llu bytes)", (unsigned long long)s.offset,
               (unsigned long long)s.size, (unsigned long long)c->size);
        return refuse_entry(c, s.type, ok);
    }
    if (s.offset < *prev_end) {
        REPORT(c, RADM_PROBLEM_SECTION_ORDER, where, eoff + RADM_DIR(offset),
               "payload at %llu overlaps what comes before it (which ends at %llu)", (unsigned long long)s.offset,
               (unsigned long long)*prev_end);
        return refuse_entry(c, s.type, ok);
    }
    /* After a refused entry the gap may hold its payload: not padding. */
    uint64_t nz;
    if (*ok && !all_zero(d + *prev_end, s.offset - *prev_end, &nz))
        REPORT(c, RADM_PROBLEM_PADDING, "padding", *prev_end + nz, "padding byte is not zero");
    *prev_end = s.offset + s.size;
    s.data = d + s.offset;
    return check_entry_type(c, &s, where, name, eoff);
}

/* After the last payload [2, 3]: the size field is its end rounded up to 64,
 * and the bytes up to there are zero. Returns 0 when the checker must stop. */
static int check_layout_end(checker *c, uint64_t prev_end)
{
    const uint8_t *d = c->d;
    uint64_t padded = (prev_end + RADM_ALIGN - 1) / RADM_ALIGN * RADM_ALIGN;
    uint64_t declared = rd64(d + RADM_HDR(file_size));
    if (declared != padded)
        REPORT(c, RADM_PROBLEM_FILE_SIZE, "header", RADM_HDR(file_size),
               "file size field %llu, the layout ends at %llu (last payload end rounded up to 64)",
               (unsigned long long)declared, (unsigned long long)padded);
    uint64_t tail = (c->size < padded ? c->size : padded) - prev_end;
    uint64_t nz;
    if (!all_zero(d + prev_end, tail, &nz))
        REPORT(c, RADM_PROBLEM_PADDING, "padding", prev_end + nz, "padding byte is not zero");
    return 1;
}

/* Header [3] and directory [4]. Returns 1 when the directory could be read
 * (its entries are then in c->a->sections, each with a range inside the file). */
static int check_container(checker *c)
{
    uint32_t count;
    uint64_t dir_off;
    if (!check_header(c) || !check_directory(c, &count, &dir_off)) return 0;

    /* Entries: ranges in increasing order, each after the one before. */
    int ok = 1;
    uint64_t prev_end = dir_off + (uint64_t)count * RADM_DIR_ENTRY_SIZE;
    c->a->section_count = 0;
    for (uint32_t i = 0; i < count; i++)
        if (!check_entry(c, dir_off, i, &prev_end, &ok)) return 0;
    if (ok && prev_end <= c->size) return check_layout_end(c, prev_end);
    return 1;
}

static const radm_section_info *require_section(checker *c, uint32_t type, int *missing_reported)
{
    const radm_section_info *s = section_of(c->a, type);
    for (uint32_t i = 0; i < c->broken_count; i++)
        if (c->broken_types[i] == type) return NULL; /* already reported */
    if (!s) {
        char name[5];
        radm_fourcc_string(type, name);
        if (!problem(c, RADM_PROBLEM_SECTION_MISSING, "directory", UINT64_MAX, "required section %s is missing", name))
            *missing_reported = 1;
    }
    return s;
}

/* META [5] */
static int check_meta(checker *c, const radm_section_info *s)
{
    const uint8_t *p = s->data;
    const uint64_t o = s->offset;
    const char *w = "section META";
    if (s->size != RADM_META_SIZE) {
        problem(c, RADM_PROBLEM_META_SIZE, w, o, "META has %llu bytes, must have %u", (unsigned long long)s->size,
                RADM_META_SIZE);
        return 0;
    }
    radm_meta *m = &c->a->meta;
    memcpy(m, p, sizeof *m);
    int ok = 1;
#define META_BAD(off, ...)                                             \
    do {                                                               \
        ok = 0;                                                        \
        REPORT(c, RADM_PROBLEM_META_FIELD, w, o + (off), __VA_ARGS__); \
    } while (0)
#define META_NF(off, name)                                                               \
    do {                                                                                 \
        ok = 0;                                                                          \
        REPORT(c, RADM_PROBLEM_META_NOT_FINITE, w, o + (off), "%s is not finite", name); \
    } while (0)
    if (m->patch_count < 1 || m->patch_count > 0x7FFFFFFFu)
        META_BAD(offsetof(radm_meta, patch_count), "patch_count %u is outside 1..2^31-1", m->patch_count);
    if (m->matrix_size > m->patch_count)
        META_BAD(offsetof(radm_meta, matrix_size), "matrix_size %u exceeds patch_count %u", m->matrix_size,
                 m->patch_count);
    if (m->channel_count != 1 && m->channel_count != 3)
        META_BAD(offsetof(radm_meta, channel_count), "channel_count %u is neither 1 nor 3", m->channel_count);
    if (!((m->bounces >= 1 && m->bounces <= 255) || m->bounces == RADM_BOUNCES_INFINITE))
        META_BAD(offsetof(radm_meta, bounces), "bounces %u is neither 1..255 nor 0xFFFFFFFF (infinite)", m->bounces);
    if (m->feed != RADM_FEED_EMISSION && m->feed != RADM_FEED_DIRECT)
        META_BAD(offsetof(radm_meta, feed), "feed %u is neither 1 (emission) nor 2 (direct)", m->feed);
    if (m->split != RADM_SPLIT_ZERO && m->split != RADM_SPLIT_CLAMP)
        META_BAD(offsetof(radm_meta, split), "split %u is neither 1 (zero) nor 2 (clamp)", m->split);
    if (m->dense_codec != RADM_CODEC_BC1)
        META_BAD(offsetof(radm_meta, dense_codec), "dense_codec %u: version 1 defines only 1 (BC1)", m->dense_codec);
    if (m->bc1_decoder < 1 || m->bc1_decoder > 4)
        META_BAD(offsetof(radm_meta, bc1_decoder), "bc1_decoder %u is outside 1..4", m->bc1_decoder);
    if (m->tile_size < 4 || m->tile_size > RADM_MAX_TILE_SIZE || m->tile_size % 4 != 0)
        META_BAD(offsetof(radm_meta, tile_size), "tile_size %u is not a multiple of 4 in 4..16384", m->tile_size);
    if (m->transfer >= RADM_TRANSFER_MAX_ENUM)
        META_BAD(offsetof(radm_meta, transfer), "transfer form %u is not 0 (exitance) or 1 (irradiance)", m->transfer);
    if (!is_finite_f(m->voxel_size))
        META_NF(offsetof(radm_meta, voxel_size), "voxel_size");
    else if (!(m->voxel_size > 0))
        META_BAD(offsetof(radm_meta, voxel_size), "voxel_size %g is not > 0", (double)m->voxel_size);
    for (int i = 0; i < 3; i++) {
        if (!is_finite_f(m->grid_origin[i])) META_NF(offsetof(radm_meta, grid_origin) + 4 * i, "grid_origin");
        if (m->grid_dims[i] < 1 || m->grid_dims[i] > RADM_MAX_GRID_DIM)
            META_BAD(offsetof(radm_meta, grid_dims) + 4 * i, "grid_dims[%d] %u is outside 1..2^20", i, m->grid_dims[i]);
        if (!is_finite_f(m->bounds_min[i])) META_NF(offsetof(radm_meta, bounds_min) + 4 * i, "bounds_min");
        if (!is_finite_f(m->bounds_max[i])) META_NF(offsetof(radm_meta, bounds_max) + 4 * i, "bounds_max");
        if (is_finite_f(m->bounds_min[i]) && is_finite_f(m->bounds_max[i]) && m->bounds_min[i] > m->bounds_max[i])
            META_BAD(offsetof(radm_meta, bounds_min) + 4 * i, "bounds_min[%d] %g > bounds_max %g", i,
                     (double)m->bounds_min[i], (double)m->bounds_max[i]);
    }
    if (m->reserved1 != 0) META_BAD(offsetof(radm_meta, reserved1), "reserved field is not zero");
    uint32_t nch = m->channel_count == 1 ? 1 : 3;
    for (uint32_t ch = 0; ch < 3; ch++) {
        const radm_channel_params *cp = &m->channel[ch];
        uint64_t co = offsetof(radm_meta, channel) + sizeof(radm_channel_params) * ch;
        if (ch >= nch) {
            uint64_t nz;
            if (!all_zero(p + co, sizeof(radm_channel_params), &nz))
                META_BAD(co + nz, "channel %u is unused (channel_count %u) and must be all zero", ch, m->channel_count);
            continue;
        }
        if (!is_finite_f(cp->vmax))
            META_NF(co + offsetof(radm_channel_params, vmax), "vmax");
        else if (!(cp->vmax > 0))
            META_BAD(co + offsetof(radm_channel_params, vmax), "channel %u vmax %g is not > 0", ch, (double)cp->vmax);
        if (!is_finite_f(cp->log_range))
            META_NF(co + offsetof(radm_channel_params, log_range), "log_range");
        else if (!(cp->log_range > 0))
            META_BAD(co + offsetof(radm_channel_params, log_range), "channel %u log_range %g is not > 0", ch,
                     (double)cp->log_range);
        if (!is_finite_f(cp->threshold))
            META_NF(co + offsetof(radm_channel_params, threshold), "threshold");
        else if (!(cp->threshold >= 0))
            META_BAD(co + offsetof(radm_channel_params, threshold), "channel %u threshold %g is negative", ch,
                     (double)cp->threshold);
        if (cp->reserved != 0) META_BAD(co + offsetof(radm_channel_params, reserved), "reserved field is not zero");
    }
#undef META_BAD
#undef META_NF
    if (!ok) return 0;
    c->a->padded_size = (uint32_t)(((uint64_t)m->matrix_size + 3) & ~(uint64_t)3);
    c->a->tiles_x = c->a->tiles_y = radm_tiles_per_edge(m->matrix_size, m->tile_size);
    return 1;
}


/* The (voxel, axis) half of the sort key as one integer (voxel_linear < 2^60,
 * so * 8 + axis fits 63 bits); the part is compared after it. */
static uint64_t face_key(const radm_meta *m, uint32_t i, uint32_t j, uint32_t k, uint32_t axis)
{
    return (((uint64_t)k * m->grid_dims[1] + j) * m->grid_dims[0] + i) * 8u + axis;
}

static uint64_t voxel_key(const radm_meta *m, const radm_patch *p)
{
    return face_key(m, p->voxel[0], p->voxel[1], p->voxel[2], p->axis);
}

/* SPEC 6.1: the box point must lie in, per coordinate, in binary64. */
static void point_box(const radm_meta *m, const radm_patch *p, int d, double *lo, double *hi)
{
    const double h = m->voxel_size, o = m->grid_origin[d];
    double a = o + ((double)p->voxel[d] - 0.5) * h, b = o + ((double)p->voxel[d] + 1.5) * h;
    double tol = 1e-4 * h + 1e-6 * fmax(fabs(a), fabs(b));
    *lo = a - tol;
    *hi = b + tol;
}

/* Patch i's grid cell and record fields [6.1]. Clears *rec_ok when the voxel
 * or the axis gives the patch no place (no box, no sort key). Returns 0 when
 * the checker must stop. */
static int check_patch_fields(checker *c, const char *w, const radm_patch *p, uint32_t i, uint64_t o, int *ok,
                              int *rec_ok)
{
    const radm_meta *m = &c->a->meta;
    for (int d = 0; d < 3; d++)
        if (p->voxel[d] >= m->grid_dims[d]) {
            *rec_ok = 0;
            REPORT(c, RADM_PROBLEM_PTCH_FIELD, w, o + offsetof(radm_patch, voxel) + 4 * d,
                   "patch %u: voxel[%d] %u is outside the grid (%u)", i, d, p->voxel[d], m->grid_dims[d]);
        }
    if (p->axis >= RADM_AXIS_COUNT) {
        *rec_ok = 0;
        REPORT(c, RADM_PROBLEM_PTCH_FIELD, w, o + offsetof(radm_patch, axis), "patch %u: axis %u is outside 0..5", i,
               p->axis);
    }
    if (p->flags & ~(RADM_PATCH_EMITTER | RADM_PATCH_IN_MATRIX)) {
        *ok = 0;
        REPORT(c, RADM_PROBLEM_PTCH_FIELD, w, o + offsetof(radm_patch, flags), "patch %u: flags %02x use reserved bits",
               i, p->flags);
    }
    if (p->reserved != 0) {
        *ok = 0;
        REPORT(c, RADM_PROBLEM_PTCH_FIELD, w, o + 15, "patch %u: reserved field is not zero", i);
    }
    return 1;
}

/* Patch i's point, inside its voxel's box when it has one, and its area
 * [6.1]. Returns 0 when the checker must stop. */
static int check_patch_geometry(checker *c, const char *w, const radm_patch *p, uint32_t i, uint64_t o, int *ok,
                                int rec_ok)
{
    const radm_meta *m = &c->a->meta;
    for (int d = 0; d < 3; d++) {
        if (!is_finite_f(p->point[d])) {
            *ok = 0;
            REPORT(c, RADM_PROBLEM_PTCH_NOT_FINITE, w, o + 40 + 4 * d, "patch %u: point is not finite", i);
            continue;
        }
        if (!rec_ok) continue; /* no box for a voxel outside the grid */
        double lo, hi;
        point_box(m, p, d, &lo, &hi);
        if (!((double)p->point[d] >= lo && (double)p->point[d] <= hi)) {
            *ok = 0;
            REPORT(c, RADM_PROBLEM_PTCH_POINT, w, o + 40 + 4 * d,
                   "patch %u: point[%d] %.9g is outside its voxel grown by half a voxel [%.9g, %.9g]", i, d,
                   (double)p->point[d], lo, hi);
        }
    }
    if (!is_finite_f(p->area)) {
        *ok = 0;
        REPORT(c, RADM_PROBLEM_PTCH_NOT_FINITE, w, o + 52, "patch %u: area is not finite", i);
    } else {
        const double face = (double)m->voxel_size * (double)m->voxel_size;
        if (!(p->area > 0.0f && (double)p->area <= face * (1.0 + 1e-4))) {
            *ok = 0;
            REPORT(c, RADM_PROBLEM_PTCH_AREA, w, o + 52, "patch %u: area %.9g is outside (0, voxel_size^2 = %.9g]", i,
                   (double)p->area, face);
        }
    }
    return 1;
}

/* Patch i's albedo and emission, and its emitter flag against the emission
 * [6.1]. Returns 0 when the checker must stop. */
static int check_patch_light(checker *c, const char *w, const radm_patch *p, uint32_t i, uint64_t o, int *ok)
{
    int emits = 0;
    for (int ch = 0; ch < 3; ch++) {
        if (!is_finite_f(p->albedo[ch])) {
            *ok = 0;
            REPORT(c, RADM_PROBLEM_PTCH_NOT_FINITE, w, o + 16 + 4 * ch, "patch %u: albedo is not finite", i);
        } else if (!(p->albedo[ch] >= 0 && p->albedo[ch] <= 1)) {
            *ok = 0;
            REPORT(c, RADM_PROBLEM_PTCH_FIELD, w, o + 16 + 4 * ch, "patch %u: albedo %g is outside [0, 1]", i,
                   (double)p->albedo[ch]);
        }
        if (!is_finite_f(p->emission[ch])) {
            *ok = 0;
            REPORT(c, RADM_PROBLEM_PTCH_NOT_FINITE, w, o + 28 + 4 * ch, "patch %u: emission is not finite", i);
        } else if (!(p->emission[ch] >= 0)) {
            *ok = 0;
            REPORT(c, RADM_PROBLEM_PTCH_FIELD, w, o + 28 + 4 * ch, "patch %u: emission %g is negative", i,
                   (double)p->emission[ch]);
        } else if (p->emission[ch] > 0) {
            emits = 1;
        }
    }
    if (emits != !!(p->flags & RADM_PATCH_EMITTER)) {
        *ok = 0;
        REPORT(c, RADM_PROBLEM_PTCH_FIELD, w, o + 13, "patch %u: emitter flag %d but emission is %s", i,
               !!(p->flags & RADM_PATCH_EMITTER), emits ? "positive" : "zero");
    }
    return 1;
}

/* The last placed patch, which the next must follow in sort order. */
typedef struct patch_order {
    uint64_t prev_key;
    unsigned prev_part;
    int have_prev;
} patch_order;

/* Patch i after the one before it in (voxel index, axis, part) order, parts
 * without a gap [6.2]. Returns 0 when the checker must stop. */
static int check_patch_order(checker *c, const char *w, const radm_patch *p, uint32_t i, uint64_t o, int *ok,
                             patch_order *po)
{
    const radm_meta *m = &c->a->meta;
    uint64_t key = voxel_key(m, p);
    if (po->have_prev && (key < po->prev_key || (key == po->prev_key && p->part <= po->prev_part))) {
        *ok = 0;
        REPORT(c, RADM_PROBLEM_PTCH_ORDER, w, o, "patch %u is %s the one before it in (voxel index, axis, part) order",
               i, key == po->prev_key && p->part == po->prev_part ? "a duplicate of" : "not after");
    } else {
        /* Parts of one face are 0, 1, 2, ... without a gap. */
        unsigned want_part = po->have_prev && key == po->prev_key ? po->prev_part + 1u : 0u;
        if (p->part != want_part) {
            *ok = 0;
            REPORT(c, RADM_PROBLEM_PTCH_PART, w, o + 14,
                   "patch %u: part %u of voxel (%u, %u, %u) axis %u should be %u (parts are 0..k-1)", i, p->part,
                   p->voxel[0], p->voxel[1], p->voxel[2], p->axis, want_part);
        }
    }
    po->prev_key = key;
    po->prev_part = p->part;
    po->have_prev = 1;
    return 1;
}

/* PTCH [6] */
static int check_patches(checker *c, const radm_section_info *s)
{
    const radm_meta *m = &c->a->meta;
    const char *w = "section PTCH";
    uint64_t want = (uint64_t)m->patch_count * RADM_PATCH_SIZE;
    if (s->size != want) {
        problem(c, RADM_PROBLEM_PTCH_SIZE, w, s->offset, "PTCH has %llu bytes, patch_count %u needs %llu",
                (unsigned long long)s->size, m->patch_count, (unsigned long long)want);
        return 0;
    }
    int ok = 1;
    uint32_t in_matrix = 0;
    patch_order po = {0, 0, 0};
    for (uint32_t i = 0; i < m->patch_count; i++) {
        radm_patch p;
        memcpy(&p, s->data + (uint64_t)i * RADM_PATCH_SIZE, sizeof p);
        uint64_t o = s->offset + (uint64_t)i * RADM_PATCH_SIZE;
        int rec_ok = 1;
        if (!check_patch_fields(c, w, &p, i, o, &ok, &rec_ok)) return 0;
        if (!check_patch_geometry(c, w, &p, i, o, &ok, rec_ok)) return 0;
        if (!check_patch_light(c, w, &p, i, o, &ok)) return 0;
        if (p.flags & RADM_PATCH_IN_MATRIX) in_matrix++;
        if (!rec_ok) {
            ok = 0;
            continue;
        }
        if (!check_patch_order(c, w, &p, i, o, &ok, &po)) return 0;
    }
    if (in_matrix != m->matrix_size) {
        ok = 0;
        REPORT(c, RADM_PROBLEM_PTCH_MATRIX_COUNT, w, s->offset, "%u patches are flagged in-matrix, matrix_size is %u",
               in_matrix, m->matrix_size);
    }
    if (ok) c->a->patches = (const radm_patch *)(const void *)s->data;
    return ok;
}

/* PERM [7] */
static int check_perm(checker *c, const radm_section_info *s, int patches_ok)
{
    const radm_meta *m = &c->a->meta;
    const char *w = "section PERM";
    uint64_t want = (uint64_t)m->matrix_size * 4;
    if (s->size != want) {
        problem(c, RADM_PROBLEM_PERM_SIZE, w, s->offset, "PERM has %llu bytes, matrix_size %u needs %llu",
                (unsigned long long)s->size, m->matrix_size, (unsigned long long)want);
        return 0;
    }
    /* N is bounded by the PTCH payload present (56 bytes a patch), so this
     * bitmap is at most 1/320 of the file. */
    const size_t seen_bytes = (size_t)m->patch_count / 8 + 1;
    uint8_t *seen = radm_c_alloc_(c->al, seen_bytes);
    if (seen) memset(seen, 0, seen_bytes);
    if (!seen) {
        radm_error_set(c->err, RADM_ERROR_OUT_OF_MEMORY, NULL, w, s->offset, "no memory for a %u-bit bitmap",
                       m->patch_count);
        c->stopped = 1;
        return 0;
    }
    int ok = 1;
    for (uint32_t i = 0; i < m->matrix_size && !c->stopped; i++) {
        uint32_t p = rd32(s->data + 4 * (uint64_t)i);
        uint64_t o = s->offset + 4 * (uint64_t)i;
        if (p >= m->patch_count) {
            ok = 0;
            problem(c, RADM_PROBLEM_PERM_VALUE, w, o, "storage %u maps to patch %u, past patch_count %u", i, p,
                    m->patch_count);
            continue;
        }
        if (seen[p / 8] & (1u << (p % 8))) {
            ok = 0;
            problem(c, RADM_PROBLEM_PERM_VALUE, w, o, "patch %u appears twice", p);
            continue;
        }
        seen[p / 8] |= (uint8_t)(1u << (p % 8));
        if (patches_ok && !(c->a->patches[p].flags & RADM_PATCH_IN_MATRIX)) {
            ok = 0;
            problem(c, RADM_PROBLEM_PERM_VALUE, w, o, "storage %u maps to patch %u, which is not flagged in-matrix", i,
                    p);
        }
    }
    radm_c_release_(c->al, seen);
    if (c->stopped) return 0;
    if (ok) c->a->perm = (const uint32_t *)(const void *)s->data;
    return ok;
}

void radm_tile_extent(const radm_asset *asset, uint32_t tile_x, uint32_t tile_y, uint32_t *width, uint32_t *height)
{
    uint32_t ts = asset->meta.tile_size, mp = asset->padded_size;
    uint64_t x0 = (uint64_t)tile_x * ts, y0 = (uint64_t)tile_y * ts;
    *width = (uint32_t)(mp - x0 < ts ? mp - x0 : ts);
    *height = (uint32_t)(mp - y0 < ts ? mp - y0 : ts);
}

/* TDIR and DENS [8] */
static int check_tiles(checker *c, const radm_section_info *td, const radm_section_info *dn)
{
    radm_asset *a = c->a;
    const char *w = "section TDIR";
    uint64_t tiles = (uint64_t)a->tiles_x * a->tiles_y;
    uint64_t want = tiles * RADM_TILE_ENTRY_SIZE;
    if (td->size != want) {
        problem(c, RADM_PROBLEM_TDIR_SIZE, w, td->offset, "TDIR has %llu bytes, %u x %u tiles need %llu",
                (unsigned long long)td->size, a->tiles_x, a->tiles_y, (unsigned long long)want);
        return 0;
    }
    int ok = 1;
    uint64_t prev_end = 0, nz;
    for (uint64_t t = 0; t < tiles; t++) {
        const uint8_t *e = td->data + t * RADM_TILE_ENTRY_SIZE;
        uint64_t o = td->offset + t * RADM_TILE_ENTRY_SIZE;
        uint64_t off = rd64(e + RADM_TILE(offset));
        uint32_t size = rd32(e + RADM_TILE(size)), flags = rd32(e + RADM_TILE(flags));
        uint32_t tx = (uint32_t)(t % a->tiles_x), ty = (uint32_t)(t / a->tiles_x);
        if (flags & ~RADM_TILE_PRESENT) {
            ok = 0;
            REPORT(c, RADM_PROBLEM_TDIR_ENTRY, w, o + RADM_TILE(flags), "tile (%u, %u): flags %08x use reserved bits",
                   tx, ty, flags);
        }
        if (!(flags & RADM_TILE_PRESENT)) {
            if (off != 0 || size != 0) {
                ok = 0;
                REPORT(c, RADM_PROBLEM_TDIR_ENTRY, w, o, "tile (%u, %u) is absent but has offset/size", tx, ty);
            }
            continue;
        }
        uint32_t tw, th;
        radm_tile_extent(a, tx, ty, &tw, &th);
        uint64_t bytes = (uint64_t)(tw / 4) * (th / 4) * 8;
        if (size != bytes) {
            ok = 0;
            REPORT(c, RADM_PROBLEM_TDIR_ENTRY, w, o + RADM_TILE(size),
                   "tile (%u, %u) has %u bytes, its %ux%u texels need %llu", tx, ty, size, tw, th,
                   (unsigned long long)bytes);
            continue;
        }
        if (off % RADM_ALIGN != 0) {
            ok = 0;
            REPORT(c, RADM_PROBLEM_TDIR_ENTRY, w, o, "tile (%u, %u) offset %llu is not a multiple of 64", tx, ty,
                   (unsigned long long)off);
            continue;
        }
        if (!dn) continue;
        if (off > dn->size || size > dn->size - off) {
            ok = 0;
            REPORT(c, RADM_PROBLEM_TDIR_ENTRY, w, o,
                   "tile (%u, %u) [%llu, +%u) runs past the DENS payload (%llu bytes)", tx, ty, (unsigned long long)off,
                   size, (unsigned long long)dn->size);
            continue;
        }
        if (off < prev_end) {
            ok = 0;
            REPORT(c, RADM_PROBLEM_DENS_LAYOUT, w, o, "tile (%u, %u) at %llu overlaps or precedes the tile before it",
                   tx, ty, (unsigned long long)off);
            continue;
        }
        if (!all_zero(dn->data + prev_end, off - prev_end, &nz)) {
            ok = 0;
            REPORT(c, RADM_PROBLEM_PADDING, "section DENS", dn->offset + prev_end + nz,
                   "padding byte between tiles is not zero");
        }
        prev_end = off + size;
    }
    if (dn && ok && prev_end != dn->size) {
        ok = 0;
        REPORT(c, RADM_PROBLEM_DENS_LAYOUT, "section DENS", dn->offset + prev_end,
               "DENS has %llu bytes, its tiles end at %llu", (unsigned long long)dn->size,
               (unsigned long long)prev_end);
    }
    /* Texels past M (rows and columns M..Mp-1) must decode to black, so a
     * shader that sums whole texture rows adds nothing from them. */
    uint32_t msize = a->meta.matrix_size;
    if (ok && dn && msize % 4 != 0) {
        uint32_t ts = a->meta.tile_size, last_block = (a->padded_size - 4) / 4;
        for (uint32_t t = 0; t < tiles; t++) {
            const uint8_t *e = td->data + (uint64_t)t * RADM_TILE_ENTRY_SIZE;
            if (!(rd32(e + RADM_TILE(flags)) & RADM_TILE_PRESENT)) continue;
            uint32_t tx = t % a->tiles_x, ty = t / a->tiles_x, tw, th;
            radm_tile_extent(a, tx, ty, &tw, &th);
            for (uint32_t by = 0; by < th / 4; by++)
                for (uint32_t bx = 0; bx < tw / 4; bx++) {
                    uint32_t gbx = tx * (ts / 4) + bx, gby = ty * (ts / 4) + by;
                    if (gbx != last_block && gby != last_block) continue;
                    uint64_t boff = rd64(e) + ((uint64_t)by * (tw / 4) + bx) * 8;
                    uint8_t rgb[16][3];
                    radm_bc1_decode_block(dn->data + boff, (radm_bc1_decoder)a->meta.bc1_decoder, rgb);
                    for (uint32_t texel = 0; texel < 16; texel++) {
                        uint32_t col = gbx * 4 + texel % 4, row = gby * 4 + texel / 4;
                        if ((col >= msize || row >= msize) && (rgb[texel][0] | rgb[texel][1] | rgb[texel][2])) {
                            ok = 0;
                            REPORT(c, RADM_PROBLEM_DENS_PADDING, "section DENS", dn->offset + boff,
                                   "texel (%u, %u) is padding (M = %u) but decodes to (%u, %u, %u), not black", col,
                                   row, msize, rgb[texel][0], rgb[texel][1], rgb[texel][2]);
                            break;
                        }
                    }
                }
        }
    }
    if (ok && dn) {
        a->tiles = (const radm_tile_entry *)(const void *)td->data;
        a->dense = dn->data;
        a->dense_size = dn->size;
    }
    return ok && dn;
}

/* SPRS [10] */
static int check_sparse(checker *c, const radm_section_info *s)
{
    radm_asset *a = c->a;
    const radm_meta *m = &a->meta;
    const char *w = "section SPRS";
    uint64_t rows_bytes = ((uint64_t)m->matrix_size + 1) * 4;
    if (s->size < rows_bytes) {
        problem(c, RADM_PROBLEM_SPRS_SIZE, w, s->offset, "SPRS has %llu bytes, its row_start alone needs %llu",
                (unsigned long long)s->size, (unsigned long long)rows_bytes);
        return 0;
    }
    const uint8_t *rs = s->data;
    uint32_t nnz = rd32(rs + 4 * (uint64_t)m->matrix_size);
    uint64_t want = rows_bytes + (uint64_t)nnz * 4 * (1 + m->channel_count);
    if (s->size != want) {
        problem(c, RADM_PROBLEM_SPRS_SIZE, w, s->offset, "SPRS has %llu bytes, M %u and nnz %u need %llu",
                (unsigned long long)s->size, m->matrix_size, nnz, (unsigned long long)want);
        return 0;
    }
    if (nnz == 0) {
        problem(c, RADM_PROBLEM_SPRS_ROWS, w, s->offset + 4 * (uint64_t)m->matrix_size,
                "SPRS holds no entries: leave the section out instead");
        return 0;
    }
    if (rd32(rs) != 0) {
        problem(c, RADM_PROBLEM_SPRS_ROWS, w, s->offset, "row_start[0] is %u, must be 0", rd32(rs));
        return 0;
    }
    for (uint32_t r = 0; r < m->matrix_size; r++) {
        uint32_t b = rd32(rs + 4 * (uint64_t)r), e = rd32(rs + 4 * (uint64_t)r + 4);
        if (e < b) {
            problem(c, RADM_PROBLEM_SPRS_ROWS, w, s->offset + 4 * (uint64_t)r + 4,
                    "row_start[%u] %u is below row_start[%u] %u", r + 1, e, r, b);
            return 0;
        }
    }
    int ok = 1;
    const uint8_t *col = s->data + rows_bytes;
    uint64_t col_off = s->offset + rows_bytes;
    for (uint32_t r = 0; r < m->matrix_size; r++) {
        uint32_t b = rd32(rs + 4 * (uint64_t)r), e = rd32(rs + 4 * (uint64_t)r + 4);
        for (uint32_t k = b; k < e; k++) {
            uint32_t cc = rd32(col + 4 * (uint64_t)k);
            if (cc >= m->matrix_size) {
                ok = 0;
                REPORT(c, RADM_PROBLEM_SPRS_COLS, w, col_off + 4 * (uint64_t)k, "row %u: column %u is past M %u", r, cc,
                       m->matrix_size);
            } else if (k > b && cc <= rd32(col + 4 * (uint64_t)k - 4)) {
                ok = 0;
                REPORT(c, RADM_PROBLEM_SPRS_COLS, w, col_off + 4 * (uint64_t)k,
                       "row %u: columns are not strictly increasing", r);
            }
        }
    }
    const uint8_t *val = col + 4 * (uint64_t)nnz;
    uint64_t val_off = col_off + 4 * (uint64_t)nnz;
    uint64_t nval = (uint64_t)nnz * m->channel_count;
    for (uint64_t k = 0; k < nval; k++) {
        float v = rdf32(val + 4 * k);
        if (!is_finite_f(v)) { /* any sign: the residual after the dense decode (SPEC 10) */
            ok = 0;
            REPORT(c, RADM_PROBLEM_SPRS_VALUE, w, val_off + 4 * k, "value %llu (%g) is not finite",
                   (unsigned long long)k, (double)v);
        }
    }
    if (ok) {
        a->has_sparse = 1;
        a->sparse_nnz = nnz;
        a->sparse_row_start = (const uint32_t *)(const void *)rs;
        a->sparse_col = (const uint32_t *)(const void *)col;
        a->sparse_value = (const float *)(const void *)val;
    }
    return ok;
}

/* EMIT [11] */
static int check_emitters(checker *c, const radm_section_info *s, int perm_ok)
{
    radm_asset *a = c->a;
    const radm_meta *m = &a->meta;
    const char *w = "section EMIT";
    if (s->size < 8) {
        problem(c, RADM_PROBLEM_EMIT_SIZE, w, s->offset, "EMIT has %llu bytes, its header needs %u",
                (unsigned long long)s->size, (unsigned)sizeof(radm_disk_emit));
        return 0;
    }
    uint32_t k = rd32(s->data + offsetof(radm_disk_emit, count));
    int ok = 1;
    if (rd32(s->data + offsetof(radm_disk_emit, reserved)) != 0) {
        ok = 0;
        REPORT(c, RADM_PROBLEM_EMIT_SIZE, w, s->offset + offsetof(radm_disk_emit, reserved),
               "reserved field is not zero");
    }
    uint64_t want = sizeof(radm_disk_emit) + (uint64_t)k * 4 * (1 + (uint64_t)m->matrix_size);
    if (k == 0 || s->size != want) {
        problem(c, RADM_PROBLEM_EMIT_SIZE, w, s->offset, "EMIT has %llu bytes, K %u and M %u need %llu (K >= 1)",
                (unsigned long long)s->size, k, m->matrix_size, (unsigned long long)want);
        return 0;
    }
    const uint8_t *idx = s->data + sizeof(radm_disk_emit);
    for (uint32_t e = 0; e < k; e++) {
        uint32_t v = rd32(idx + 4 * (uint64_t)e);
        uint64_t o = s->offset + sizeof(radm_disk_emit) + 4 * (uint64_t)e;
        if (v >= m->matrix_size) {
            ok = 0;
            REPORT(c, RADM_PROBLEM_EMIT_INDEX, w, o, "emitter %u: storage index %u is past M %u", e, v, m->matrix_size);
            continue;
        }
        if (e > 0 && v <= rd32(idx + 4 * (uint64_t)e - 4)) {
            ok = 0;
            REPORT(c, RADM_PROBLEM_EMIT_INDEX, w, o, "emitter %u: indices are not strictly increasing", e);
        }
        if (perm_ok && a->patches && !(a->patches[a->perm[v]].flags & RADM_PATCH_EMITTER)) {
            ok = 0;
            REPORT(c, RADM_PROBLEM_EMIT_INDEX, w, o, "emitter %u: storage %u (patch %u) is not flagged emitter", e, v,
                   a->perm[v]);
        }
    }
    if (perm_ok && a->patches && ok) {
        uint32_t emitters = 0;
        for (uint32_t r = 0; r < m->matrix_size; r++)
            if (a->patches[a->perm[r]].flags & RADM_PATCH_EMITTER) emitters++;
        if (emitters != k) {
            ok = 0;
            REPORT(c, RADM_PROBLEM_EMIT_INDEX, w, s->offset, "EMIT lists %u emitters, the matrix has %u", k, emitters);
        }
    }
    const uint8_t *ff = idx + 4 * (uint64_t)k;
    uint64_t ff_off = s->offset + 8 + 4 * (uint64_t)k;
    uint64_t nval = (uint64_t)k * m->matrix_size;
    for (uint64_t i = 0; i < nval; i++) {
        float v = rdf32(ff + 4 * i);
        if (!is_finite_f(v) || !(v >= 0 && v <= 1)) {
            ok = 0;
            REPORT(c, RADM_PROBLEM_EMIT_VALUE, w, ff_off + 4 * i, "form factor %llu (%g) is not finite in [0, 1]",
                   (unsigned long long)i, (double)v);
        }
    }
    if (ok) {
        a->emitter_count = k;
        a->emitter_index = (const uint32_t *)(const void *)idx;
        a->emitter_ff = (const float *)(const void *)ff;
    }
    return ok;
}

/* An unsigned LEB128 varint [11a] at p, before end: its length in bytes,
 * 0 when it is cut off by end, runs past 64 bits (10 bytes) or is not
 * minimal (a last byte 0 after others). */
static uint32_t get_varint(const uint8_t *p, const uint8_t *end, uint64_t *v)
{
    uint64_t x = 0;
    for (uint32_t n = 0; n < 10 && p + n < end; n++) {
        const uint8_t b = p[n];
        if (n == 9 && b > 1) return 0;
        x |= (uint64_t)(b & 0x7Fu) << (7 * n);
        if (!(b & 0x80u)) {
            if (n > 0 && b == 0) return 0;
            *v = x;
            return n + 1;
        }
    }
    return 0;
}

/* RCVR [11a]: the head and the size. */
static int check_receiver_head(checker *c, const radm_section_info *s, const char *w, uint32_t *count,
                               uint32_t *entries)
{
    const radm_meta *m = &c->a->meta;
    if (s->size < sizeof(radm_disk_rcvr)) {
        problem(c, RADM_PROBLEM_RCVR_SIZE, w, s->offset, "RCVR has %llu bytes, its header needs %u",
                (unsigned long long)s->size, (unsigned)sizeof(radm_disk_rcvr));
        return 0;
    }
    const uint8_t *d = s->data;
    const uint32_t n = rd32(d + offsetof(radm_disk_rcvr, count)), e = rd32(d + offsetof(radm_disk_rcvr, entries));
    const uint32_t sub = rd32(d + offsetof(radm_disk_rcvr, subdiv)), rays = rd32(d + offsetof(radm_disk_rcvr, rays));
    const uint32_t scale = rd32(d + offsetof(radm_disk_rcvr, scale));
    int ok = 1;
    for (int k = 0; k < 3; k++)
        if (rd32(d + offsetof(radm_disk_rcvr, reserved) + 4 * (size_t)k) != 0) {
            ok = 0;
            REPORT(c, RADM_PROBLEM_RCVR_SIZE, w, s->offset + offsetof(radm_disk_rcvr, reserved) + 4 * (uint64_t)k,
                   "reserved field is not zero");
        }
    if (sub < 2 || sub > 8 || rays == 0) {
        ok = 0;
        REPORT(c, RADM_PROBLEM_RCVR_SIZE, w, s->offset + offsetof(radm_disk_rcvr, subdiv),
               "subdivision %u (2..8) or rays %u (at least 1)", sub, rays);
    }
    if (scale == 0 || scale > RADM_RECEIVER_SCALE_MAX) {
        ok = 0;
        REPORT(c, RADM_PROBLEM_RCVR_SIZE, w, s->offset + offsetof(radm_disk_rcvr, scale), "scale %u is not 1..2^24",
               scale);
    }
    for (int k = 0; k < 3 && ok; k++)
        if ((uint64_t)m->grid_dims[k] * sub > RADM_MAX_GRID_DIM) {
            ok = 0;
            REPORT(c, RADM_PROBLEM_RCVR_SIZE, w, s->offset + offsetof(radm_disk_rcvr, subdiv),
                   "the fine grid has %llu cells along axis %d (limit %u)", (unsigned long long)m->grid_dims[k] * sub,
                   k, RADM_MAX_GRID_DIM);
        }
    /* each receiver takes 2 bytes at least, each entry 2 more */
    const uint64_t least = sizeof(radm_disk_rcvr) + 2 * (uint64_t)n + 2 * (uint64_t)e;
    if (n == 0 || s->size < least) {
        problem(c, RADM_PROBLEM_RCVR_SIZE, w, s->offset,
                "RCVR has %llu bytes, %u receivers and %u entries need %llu at least (and one receiver)",
                (unsigned long long)s->size, n, e, (unsigned long long)least);
        return 0;
    }
    *count = n;
    *entries = e;
    return ok;
}

/* RCVR [11a]: the stream, walked once: slots increasing inside the fine
 * grid, the entry counts adding up to E, patches increasing within a
 * receiver and below N, codes 1..scale with a receiver's sum at most scale,
 * and nothing after the last receiver. A varint cut off or not minimal ends
 * the walk (what follows it cannot be read). */
static int check_receivers(checker *c, const radm_section_info *s)
{
    radm_asset *a = c->a;
    const radm_meta *m = &a->meta;
    const char *w = "section RCVR";
    uint32_t n = 0, e = 0;
    if (!check_receiver_head(c, s, w, &n, &e)) return 0;
    const uint32_t sub = rd32(s->data + offsetof(radm_disk_rcvr, subdiv));
    const uint32_t scale = rd32(s->data + offsetof(radm_disk_rcvr, scale));
    const uint64_t slots = (uint64_t)m->grid_dims[0] * sub * m->grid_dims[1] * sub * m->grid_dims[2] * sub * 6u;
    const uint8_t *base = s->data + sizeof(radm_disk_rcvr), *end = s->data + s->size, *p = base;
    const uint64_t o = s->offset + sizeof(radm_disk_rcvr);
    uint64_t slot = 0, total = 0, v = 0;
    int ok = 1;
#define RCVR_VARINT(id, what)                                                                                      \
    do {                                                                                                           \
        const uint32_t len_ = get_varint(p, end, &v);                                                              \
        if (!len_) {                                                                                               \
            problem(c, (id), w, o + (uint64_t)(p - base), "receiver %u: %s is cut off or not a minimal varint", r, \
                    (what));                                                                                       \
            return 0;                                                                                              \
        }                                                                                                          \
        p += len_;                                                                                                 \
    } while (0)
    for (uint32_t r = 0; r < n; r++) {
        const uint64_t at = o + (uint64_t)(p - base), from = r ? slot : 0;
        RCVR_VARINT(RADM_PROBLEM_RCVR_SLOT, "its slot step");
        if ((r > 0 && v == 0) || v >= slots - from) {
            problem(c, RADM_PROBLEM_RCVR_SLOT, w, at,
                    "receiver %u: slot step %llu is 0 (not increasing) or past the fine grid's %llu slots", r,
                    (unsigned long long)v, (unsigned long long)slots);
            return 0;
        }
        slot = from + v;
        const uint64_t at_count = o + (uint64_t)(p - base);
        RCVR_VARINT(RADM_PROBLEM_RCVR_ENTRY, "its entry count");
        if (v > (uint64_t)e - total) {
            problem(c, RADM_PROBLEM_RCVR_ENTRY, w, at_count, "receiver %u: %llu entries, past the %u of the head", r,
                    (unsigned long long)v, e);
            return 0;
        }
        const uint32_t k_count = (uint32_t)v;
        uint64_t patch = 0, sum = 0;
        for (uint32_t k = 0; k < k_count; k++) {
            const uint64_t at_patch = o + (uint64_t)(p - base);
            RCVR_VARINT(RADM_PROBLEM_RCVR_ENTRY, "a patch step");
            if ((k > 0 && v == 0) || v >= (uint64_t)m->patch_count - (k ? patch : 0)) {
                ok = 0;
                REPORT(c, RADM_PROBLEM_RCVR_ENTRY, w, at_patch,
                       "receiver %u: patch step %llu is 0 (not increasing) or past the %u patches", r,
                       (unsigned long long)v, m->patch_count);
                patch = m->patch_count; /* the next steps are all past it */
            } else {
                patch = (k ? patch : 0) + v;
            }
            const uint64_t at_code = o + (uint64_t)(p - base);
            RCVR_VARINT(RADM_PROBLEM_RCVR_ENTRY, "a weight code");
            if (v == 0 || v > scale) {
                ok = 0;
                REPORT(c, RADM_PROBLEM_RCVR_ENTRY, w, at_code, "receiver %u: weight code %llu is not 1..%u (scale)", r,
                       (unsigned long long)v, scale);
            } else {
                sum += v;
            }
        }
        if (sum > scale) {
            ok = 0;
            REPORT(c, RADM_PROBLEM_RCVR_ENTRY, w, at_count, "receiver %u: its weights sum to %llu / %u, over 1", r,
                   (unsigned long long)sum, scale);
        }
        total += k_count;
    }
#undef RCVR_VARINT
    if (p != end) {
        problem(c, RADM_PROBLEM_RCVR_SIZE, w, o + (uint64_t)(p - base),
                "the last receiver ends %llu bytes before the payload", (unsigned long long)(end - p));
        return 0;
    }
    if (total != e) {
        problem(c, RADM_PROBLEM_RCVR_ENTRY, w, s->offset + offsetof(radm_disk_rcvr, entries),
                "the receivers have %llu entries, the head says %u", (unsigned long long)total, e);
        return 0;
    }
    if (ok) {
        a->receiver_count = n;
        a->receiver_entries = e;
        a->receiver_subdiv = sub;
        a->receiver_rays = rd32(s->data + offsetof(radm_disk_rcvr, rays));
        a->receiver_scale = scale;
        a->receiver_stream = base;
        a->receiver_stream_size = s->size - sizeof(radm_disk_rcvr);
    }
    return ok;
}

void radm_decode_receivers(const radm_asset *asset, uint64_t *slot, uint32_t *first, uint32_t *patch, float *weight)
{
    const uint8_t *p = asset->receiver_stream, *end = p + asset->receiver_stream_size;
    const double scale = (double)asset->receiver_scale;
    uint64_t v = 0;
    uint32_t e = 0;
    for (uint32_t r = 0; r < asset->receiver_count; r++) {
        p += get_varint(p, end, &v);
        slot[r] = (r ? slot[r - 1] : 0) + v;
        p += get_varint(p, end, &v);
        const uint32_t k_count = (uint32_t)v;
        first[r] = e;
        for (uint32_t k = 0; k < k_count; k++, e++) {
            p += get_varint(p, end, &v);
            patch[e] = (k ? patch[e - 1] : 0) + (uint32_t)v;
            p += get_varint(p, end, &v);
            weight[e] = (float)((double)v / scale);
        }
    }
    if (asset->receiver_count) first[asset->receiver_count] = e;
}

/* PROV [12.1] */
static int check_provenance(checker *c, const radm_section_info *s)
{
    const char *w = "section PROV";
    if (s->size < sizeof(radm_disk_prov)) {
        problem(c, RADM_PROBLEM_PROV_FIELD, w, s->offset, "PROV has %llu bytes, its header needs %u",
                (unsigned long long)s->size, (unsigned)sizeof(radm_disk_prov));
        return 0;
    }
    uint32_t a_len = rd32(s->data + RADM_PROV(tool_length)), b_len = rd32(s->data + RADM_PROV(options_length));
    if (s->size != sizeof(radm_disk_prov) + (uint64_t)a_len + b_len) {
        problem(c, RADM_PROBLEM_PROV_FIELD, w, s->offset, "PROV has %llu bytes, its lengths (%u, %u) need %llu",
                (unsigned long long)s->size, a_len, b_len,
                (unsigned long long)(sizeof(radm_disk_prov) + (uint64_t)a_len + b_len));
        return 0;
    }
    int ok = 1;
    if (a_len == 0) {
        ok = 0;
        REPORT(c, RADM_PROBLEM_PROV_FIELD, w, s->offset, "tool_version is empty");
    }
    if (memchr(s->data + sizeof(radm_disk_prov), 0, (size_t)a_len + b_len)) {
        ok = 0;
        REPORT(c, RADM_PROBLEM_PROV_FIELD, w, s->offset + sizeof(radm_disk_prov), "text holds a NUL byte");
    }
    if (ok) {
        c->a->has_provenance = 1;
        c->a->scene_hash = s->data + RADM_PROV(scene_hash);
        c->a->tool_version = (const char *)s->data + 40;
        c->a->tool_version_len = a_len;
        c->a->options = (const char *)s->data + 40 + a_len;
        c->a->options_len = b_len;
    }
    return ok;
}

/* STAT [12.2] */
static int check_stats(checker *c, const radm_section_info *s)
{
    const char *w = "section STAT";
    /* The cap keeps the name-uniqueness check (quadratic) cheap on any input. */
    if (s->size == 0 || s->size % RADM_STAT_SIZE != 0 || s->size / RADM_STAT_SIZE > RADM_MAX_STATS) {
        problem(c, RADM_PROBLEM_STAT_FIELD, w, s->offset,
                "STAT has %llu bytes, not a positive multiple of 32 up to %u entries", (unsigned long long)s->size,
                RADM_MAX_STATS);
        return 0;
    }
    uint32_t n = (uint32_t)(s->size / RADM_STAT_SIZE);
    int ok = 1;
    for (uint32_t i = 0; i < n; i++) {
        const uint8_t *e = s->data + (uint64_t)i * RADM_STAT_SIZE;
        uint64_t o = s->offset + (uint64_t)i * RADM_STAT_SIZE;
        size_t len = 0;
        while (len < 24 && e[len]) len++;
        int good = len > 0 && len < 24;
        for (size_t k = 0; k < len; k++) {
            unsigned char ch = e[k];
            if (!((ch >= 'a' && ch <= 'z') || (ch >= '0' && ch <= '9') || ch == '_')) good = 0;
        }
        for (size_t k = len; k < 24; k++)
            if (e[k]) good = 0;
        if (!good) {
            ok = 0;
            REPORT(c, RADM_PROBLEM_STAT_FIELD, w, o, "statistic %u: name is not 1..23 of [a-z0-9_], NUL-padded", i);
            continue;
        }
        for (uint32_t j = 0; j < i; j++)
            if (memcmp(e, s->data + (uint64_t)j * RADM_STAT_SIZE, 24) == 0) {
                ok = 0;
                REPORT(c, RADM_PROBLEM_STAT_FIELD, w, o, "statistic %u: name repeats statistic %u", i, j);
            }
        double v;
        uint64_t u = rd64(e + RADM_STAT(value));
        memcpy(&v, &u, sizeof v);
        if (!isfinite(v)) {
            ok = 0;
            REPORT(c, RADM_PROBLEM_STAT_FIELD, w, o + RADM_STAT(value), "statistic %u: value is not finite", i);
        }
    }
    if (ok) {
        c->a->stat_count = n;
        c->a->stats = (const radm_stat *)(const void *)s->data;
    }
    return ok;
}

/* The sections that hang off META, in dependency order. */
static void check_matrix_sections(checker *c, const radm_section_info *meta, const radm_section_info *ptch,
                                  const radm_section_info *perm, const radm_section_info *tdir,
                                  const radm_section_info *dens)
{
    if (!meta || !check_meta(c, meta) || c->stopped) return;
    int patches_ok = ptch && check_patches(c, ptch);
    if (c->stopped) return;
    int perm_ok = perm && check_perm(c, perm, patches_ok);
    if (c->stopped) return;
    if (tdir) check_tiles(c, tdir, dens);
    if (c->stopped) return;
    const radm_section_info *sprs = section_of(c->a, RADM_SECTION_SPRS);
    if (sprs) check_sparse(c, sprs);
    if (c->stopped) return;
    const radm_section_info *emit = section_of(c->a, RADM_SECTION_EMIT);
    if (emit) check_emitters(c, emit, perm_ok && patches_ok);
    if (c->stopped) return;
    const radm_section_info *rcvr = section_of(c->a, RADM_SECTION_RCVR);
    if (rcvr) check_receivers(c, rcvr);
}

static void run_checks(checker *c)
{
    if (!check_container(c) || c->stopped) return;
    int missing = 0;
    const radm_section_info *meta = require_section(c, RADM_SECTION_META, &missing);
    const radm_section_info *ptch = require_section(c, RADM_SECTION_PTCH, &missing);
    const radm_section_info *perm = require_section(c, RADM_SECTION_PERM, &missing);
    const radm_section_info *tdir = require_section(c, RADM_SECTION_TDIR, &missing);
    const radm_section_info *dens = require_section(c, RADM_SECTION_DENS, &missing);
    if (c->stopped) return;
    check_matrix_sections(c, meta, ptch, perm, tdir, dens);
    if (c->stopped) return;
    /* PROV and STAT do not depend on META: checked even when it is broken. */
    const radm_section_info *prov = section_of(c->a, RADM_SECTION_PROV);
    if (prov) check_provenance(c, prov);
    if (c->stopped) return;
    const radm_section_info *stat = section_of(c->a, RADM_SECTION_STAT);
    if (stat) check_stats(c, stat);
}

radm_result radm_parse(const void *data, size_t size, radm_asset *out, radm_error *err)
{
    return radm_parse_with(data, size, NULL, out, err);
}

radm_result radm_parse_with(const void *data, size_t size, const radm_allocator *allocator, radm_asset *out,
                            radm_error *err)
{
    if (!radm_c_allocator_ok_(allocator))
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, NULL, "allocator", UINT64_MAX,
                              "give both alloc and release, or neither");
    if (!out || (!data && size)) {
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, NULL, "radm_parse", UINT64_MAX, "no output or no data");
    }
    memset(out, 0, sizeof *out);
    if (!host_is_little_endian())
        return radm_error_set(err, RADM_ERROR_UNSUPPORTED, NULL, "radm_parse", UINT64_MAX,
                              "this reader supports little-endian hosts only");
    if ((uintptr_t)data % 8 != 0)
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, NULL, "radm_parse", UINT64_MAX,
                              "data must be 8-byte aligned for zero-copy views");
    /* A caller's err that already holds an error must not hide this result. */
    radm_error mine = {0};
    checker c = {.d = data, .size = size, .a = out, .stop_first = 1, .err = &mine, .al = allocator};
    run_checks(&c);
    if (mine.code != RADM_OK) {
        if (err && err->code == RADM_OK) *err = mine;
        radm_result code = mine.code;
        memset(out, 0, sizeof *out);
        return code;
    }
    out->data = data;
    out->size = size;
    return RADM_OK;
}

size_t radm_validate(const void *data, size_t size, radm_problem_callback callback, void *user)
{
    return radm_validate_with(data, size, NULL, callback, user);
}

size_t radm_validate_with(const void *data, size_t size, const radm_allocator *allocator,
                          radm_problem_callback callback, void *user)
{
    static const uint64_t empty[1]; /* 8-byte aligned: no data is no alignment problem */
    if (!radm_c_allocator_ok_(allocator)) {
        radm_problem p = {RADM_PROBLEM_TOO_MANY,
                          RADM_ERROR_INVALID_ARGUMENT,
                          "invalid-argument",
                          "",
                          "allocator",
                          UINT64_MAX,
                          "give both alloc and release, or neither"};
        if (callback) callback(user, &p);
        return 1;
    }
    if (!data) {
        data = empty;
        size = 0;
    }
    /* The views the checks read (u32 arrays, structs) need aligned bytes:
     * unaligned ones are checked as an aligned copy. */
    const int unaligned = (uintptr_t)data % 8 != 0;
    void *copy = unaligned ? radm_c_alloc_(allocator, size) : NULL;
    if (copy) {
        memcpy(copy, data, size);
        data = copy;
    }
    radm_asset *a = radm_c_alloc_(allocator, sizeof *a);
    if (a) memset(a, 0, sizeof *a);
    radm_error err = {0};
    checker c = {.d = data, .size = size, .a = a, .cb = callback, .user = user, .err = &err, .al = allocator};
    if (!a || (unaligned && !copy)) {
        radm_c_release_(allocator, a);
        radm_c_release_(allocator, copy);
        radm_problem p = {RADM_PROBLEM_TOO_MANY,  RADM_ERROR_OUT_OF_MEMORY, "out-of-memory", "", "file", UINT64_MAX,
                          "no memory to validate"};
        if (callback) callback(user, &p);
        return 1;
    }
    run_checks(&c);
    if (err.code != RADM_OK && c.count == 0) {
        /* Only an allocation failure sets err in validate mode. */
        radm_problem p = {RADM_PROBLEM_TOO_MANY, err.code, "out-of-memory", "", err.where, err.offset, err.message};
        if (callback) callback(user, &p);
        c.count = 1;
    }
    if (unaligned)
        problem(&c, RADM_PROBLEM_MEMORY_ALIGN, "memory", UINT64_MAX,
                "the bytes lie at an address that is not a multiple of 8: radm_parse needs 8-byte aligned "
                "memory (malloc's and mmap's are) for its zero-copy views; the file's own checks above ran "
                "on an aligned copy");
    radm_c_release_(allocator, a);
    radm_c_release_(allocator, copy);
    return c.count;
}

/* ---- small accessors ------------------------------------------------------------ */

const uint8_t *radm_tile_blocks(const radm_asset *asset, uint32_t tile_x, uint32_t tile_y, size_t *bytes)
{
    *bytes = 0;
    if (!asset->tiles || tile_x >= asset->tiles_x || tile_y >= asset->tiles_y) return NULL;
    const radm_tile_entry *t = &asset->tiles[(uint64_t)tile_y * asset->tiles_x + tile_x];
    if (!(t->flags & RADM_TILE_PRESENT)) return NULL;
    *bytes = t->size;
    return asset->dense + t->offset;
}

void radm_patch_center(const radm_meta *meta, const radm_patch *patch, float out[3])
{
    static const int dir[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    const int *n = dir[patch->axis < 6 ? patch->axis : 0];
    for (int d = 0; d < 3; d++)
        out[d] = (float)((double)meta->grid_origin[d] +
                         ((double)patch->voxel[d] + 0.5 + 0.5 * n[d]) * (double)meta->voxel_size);
}

/* The first patch whose (voxel, axis) key is >= key: parts follow it. */
static uint32_t lower_bound_face(const radm_asset *asset, uint64_t key)
{
    uint32_t lo = 0, hi = asset->meta.patch_count;
    while (lo < hi) {
        uint32_t mid = lo + (hi - lo) / 2;
        if (voxel_key(&asset->meta, &asset->patches[mid]) < key)
            lo = mid + 1;
        else
            hi = mid;
    }
    return lo;
}

int64_t radm_find_patch(const radm_asset *asset, uint32_t i, uint32_t j, uint32_t k, uint32_t axis)
{
    const radm_meta *m = &asset->meta;
    if (!asset->patches || i >= m->grid_dims[0] || j >= m->grid_dims[1] || k >= m->grid_dims[2] || axis >= 6) return -1;
    uint64_t key = face_key(m, i, j, k, axis);
    uint32_t at = lower_bound_face(asset, key);
    /* Parts start at 0 (checked by radm_parse), so the first match is part 0. */
    if (at < m->patch_count && voxel_key(m, &asset->patches[at]) == key) return at;
    return -1;
}

int radm_voxel_face(const double origin[3], double voxel_size, const uint32_t dims[3], const float p[3],
                    const float n[3], uint32_t voxel[3], uint32_t *axis)
{
    if (!p || !n || !(voxel_size > 0.0)) return 0;
    for (int d = 0; d < 3; d++) {
        if (!is_finite_f(p[d]) || !is_finite_f(n[d])) return 0;
        const double g = floor(((double)p[d] - origin[d]) / voxel_size);
        if (!(g >= 0.0 && g < (double)dims[d])) return 0;
        voxel[d] = (uint32_t)g;
    }
    int best = 0;
    for (int d = 1; d < 3; d++)
        if (fabsf(n[d]) > fabsf(n[best])) best = d;
    if (n[best] == 0.0f) return 0;
    *axis = (uint32_t)(2 * best + (n[best] < 0.0f));
    return 1;
}

int64_t radm_lookup_patch(const radm_asset *asset, const float p[3], const float n[3])
{
    const radm_meta *m = &asset->meta;
    if (!asset->patches) return -1;
    const double origin[3] = {m->grid_origin[0], m->grid_origin[1], m->grid_origin[2]};
    uint32_t v[3], axis;
    if (!radm_voxel_face(origin, m->voxel_size, m->grid_dims, p, n, v, &axis)) return -1;
    uint64_t key = face_key(m, v[0], v[1], v[2], axis);
    int64_t found = -1;
    double nearest = INFINITY;
    for (uint32_t at = lower_bound_face(asset, key); at < m->patch_count && voxel_key(m, &asset->patches[at]) == key;
         at++) {
        const float *q = asset->patches[at].point;
        double d2 = 0.0;
        for (int d = 0; d < 3; d++) d2 += ((double)q[d] - p[d]) * ((double)q[d] - p[d]);
        if (d2 < nearest) { /* strict: a tie keeps the lower part */
            nearest = d2;
            found = at;
        }
    }
    return found;
}
