/* writer.c: serialising a radm_write_desc into the canonical v1 layout
 * (SPEC.md section 2): header, directory, then the payloads in directory
 * order, each at the next multiple of 64, zero padding. The writer parses its
 * own output before handing it out, so it never produces a file radm_parse
 * would refuse. */
#include "radm/container.h"

#include "alloc.h"
#include "layout.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef struct out_section {
    uint32_t type;
    uint32_t flags;
    uint64_t offset;
    uint64_t size;
} out_section;

static void wr32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)v;
    p[1] = (uint8_t)(v >> 8);
    p[2] = (uint8_t)(v >> 16);
    p[3] = (uint8_t)(v >> 24);
}

static void wr64(uint8_t *p, uint64_t v)
{
    wr32(p, (uint32_t)v);
    wr32(p + 4, (uint32_t)(v >> 32));
}

/* a + b, or 0 with *ok cleared on overflow. */
static uint64_t add_ok(uint64_t a, uint64_t b, int *ok)
{
    if (b > UINT64_MAX - a) {
        *ok = 0;
        return 0;
    }
    return a + b;
}

static uint64_t align64(uint64_t v, int *ok)
{
    uint64_t r = add_ok(v, RADM_ALIGN - 1, ok);
    return r / RADM_ALIGN * RADM_ALIGN;
}

/* ---- RCVR's stream [11a] --------------------------------------------------- */

/* v as an unsigned LEB128 varint at out (when not NULL); its length. */
static uint32_t put_varint(uint8_t *out, uint64_t v)
{
    uint32_t n = 0;
    do {
        const uint8_t b = (uint8_t)(v & 0x7Fu);
        v >>= 7;
        if (out) out[n] = (uint8_t)(b | (v ? 0x80u : 0u));
        n++;
    } while (v);
    return n;
}

uint64_t radm_encode_receivers(uint32_t count, const uint64_t *slot, const uint32_t *first, const uint32_t *patch,
                               const float *weight, uint32_t scale, uint8_t *out)
{
    if (scale == 0 || scale > RADM_RECEIVER_SCALE_MAX || (count && (!slot || !first))) return 0;
    if (count && first[count] > first[0] && (!patch || !weight)) return 0;
    uint64_t size = 0;
    for (uint32_t r = 0; r < count; r++) {
        size += put_varint(out ? out + size : NULL, r ? slot[r] - slot[r - 1] : slot[0]);
        size += put_varint(out ? out + size : NULL, (uint64_t)first[r + 1] - first[r]);
        for (uint32_t k = first[r]; k < first[r + 1]; k++) {
            const double q = (double)weight[k] * (double)scale;
            if (!(q >= 0.5 && q < (double)scale + 0.5)) return 0; /* NaN too */
            size += put_varint(out ? out + size : NULL, k > first[r] ? patch[k] - patch[k - 1] : patch[k]);
            size += put_varint(out ? out + size : NULL, (uint64_t)llround(q));
        }
    }
    return size;
}

/* A file's layout: its sections in directory order, each with its place, and
 * what the payload writers need again. */
typedef struct layout {
    out_section sec[RADM_MAX_SECTIONS + 16];
    uint32_t count;
    radm_asset shape; /* meta and tile grid only: what radm_tile_extent reads */
    uint32_t tiles_edge;
    uint64_t tiles;
    uint32_t nnz; /* SPRS entries */
    size_t tool_len, opt_len;
    uint64_t total;
    int ok; /* cleared by any size that overflowed */
} layout;

#define BAD(...) radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, NULL, "radm_write_desc", UINT64_MAX, __VA_ARGS__)

/* Every count in the description has the array it counts. */
static radm_result check_desc(const radm_write_desc *desc, uint64_t tiles, radm_error *err)
{
    const radm_meta *m = &desc->meta;
    const uint32_t n = m->patch_count, msize = m->matrix_size;
    const uint32_t ch = m->channel_count;
    if (n && !desc->patches) return BAD("patch_count %u but no patches", n);
    if (msize && !desc->perm) return BAD("matrix_size %u but no perm", msize);
    if (tiles && !desc->tile_blocks) return BAD("%llu tiles but no tile_blocks", (unsigned long long)tiles);
    if (desc->sparse_row_start && (!desc->sparse_col || !desc->sparse_value))
        return BAD("sparse_row_start without sparse_col/sparse_value");
    if (desc->emitter_count && (!desc->emitter_index || !desc->emitter_ff))
        return BAD("emitter_count without emitter_index/emitter_ff");
    if (desc->receiver_count &&
        (!desc->receiver_slot || !desc->receiver_first ||
         (desc->receiver_first[desc->receiver_count] && (!desc->receiver_patch || !desc->receiver_weight))))
        return BAD("receiver_count without receiver_slot/first/patch/weight");
    for (uint32_t r = 0; r < desc->receiver_count; r++)
        if (desc->receiver_first[0] != 0 || desc->receiver_first[r + 1] < desc->receiver_first[r])
            return BAD("receiver_first does not start at 0 or decreases at receiver %u", r);
    if (desc->stat_count && !desc->stats) return BAD("stat_count without stats");
    if (desc->extra_count && !desc->extras) return BAD("extra_count without extras");
    if (ch != 1 && ch != 3) return BAD("channel_count %u is neither 1 nor 3", ch);
    if (desc->extra_count > RADM_MAX_SECTIONS) return BAD("too many extra sections");
    return RADM_OK;
}

/* The BC1 bytes of tile t: 8 for each 4x4 block of its extent. */
static uint64_t tile_bytes(const layout *l, uint64_t t)
{
    uint32_t tw, th;
    radm_tile_extent(&l->shape, (uint32_t)(t % l->tiles_edge), (uint32_t)(t / l->tiles_edge), &tw, &th);
    return (uint64_t)(tw / 4) * (th / 4) * 8;
}

/* Tile offsets inside DENS: each present tile at the next multiple of 64. */
static uint64_t dens_size(const radm_write_desc *desc, layout *l)
{
    uint64_t size = 0;
    for (uint64_t t = 0; t < l->tiles; t++) {
        if (!desc->tile_blocks[t]) continue;
        size = add_ok(align64(size, &l->ok), tile_bytes(l, t), &l->ok);
    }
    return size;
}

/* The sections the description asks for, in directory order, with their sizes. */
static radm_result list_sections(const radm_write_desc *desc, layout *l, radm_error *err)
{
    const radm_meta *m = &desc->meta;
    const uint32_t n = m->patch_count, msize = m->matrix_size;
    const uint32_t ch = m->channel_count;
    out_section *sec = l->sec;
    uint32_t count = 0;
    sec[count++] = (out_section){RADM_SECTION_META, 1, 0, RADM_META_SIZE};
    sec[count++] = (out_section){RADM_SECTION_PTCH, 1, 0, (uint64_t)n * RADM_PATCH_SIZE};
    sec[count++] = (out_section){RADM_SECTION_PERM, 1, 0, (uint64_t)msize * 4};
    sec[count++] = (out_section){RADM_SECTION_TDIR, 1, 0, l->tiles * RADM_TILE_ENTRY_SIZE};
    sec[count++] = (out_section){RADM_SECTION_DENS, 1, 0, dens_size(desc, l)};
    if (desc->sparse_row_start) {
        l->nnz = desc->sparse_row_start[msize];
        sec[count++] =
            (out_section){RADM_SECTION_SPRS, 1, 0, ((uint64_t)msize + 1) * 4 + (uint64_t)l->nnz * 4 * (1 + ch)};
    }
    if (desc->emitter_count)
        sec[count++] =
            (out_section){RADM_SECTION_EMIT, 1, 0,
                          sizeof(radm_disk_emit) + (uint64_t)desc->emitter_count * 4 * (1 + (uint64_t)msize)};
    if (desc->receiver_count) {
        const uint64_t bytes =
            radm_encode_receivers(desc->receiver_count, desc->receiver_slot, desc->receiver_first, desc->receiver_patch,
                                  desc->receiver_weight, desc->receiver_scale, NULL);
        if (!bytes) return BAD("receiver_scale %u (1..2^24) or a receiver weight not on it", desc->receiver_scale);
        sec[count++] = (out_section){RADM_SECTION_RCVR, 0, 0, sizeof(radm_disk_rcvr) + bytes};
    }
    if (desc->tool_version) {
        l->tool_len = strlen(desc->tool_version);
        l->opt_len = desc->options ? strlen(desc->options) : 0;
        if (l->tool_len > 0xFFFFFFFFu || l->opt_len > 0xFFFFFFFFu) return BAD("provenance text too long");
        sec[count++] =
            (out_section){RADM_SECTION_PROV, 0, 0, sizeof(radm_disk_prov) + (uint64_t)l->tool_len + l->opt_len};
    }
    if (desc->stat_count)
        sec[count++] = (out_section){RADM_SECTION_STAT, 0, 0, (uint64_t)desc->stat_count * RADM_STAT_SIZE};
    for (uint32_t i = 0; i < desc->extra_count; i++) {
        if (desc->extras[i].size && !desc->extras[i].data) return BAD("extra section %u has no data", i);
        sec[count++] = (out_section){desc->extras[i].type, desc->extras[i].flags, 0, desc->extras[i].size};
    }
    if (count > RADM_MAX_SECTIONS) return BAD("%u sections, at most %u", count, RADM_MAX_SECTIONS);
    l->count = count;
    return RADM_OK;
}

#undef BAD

/* Payload offsets after the header and directory, each at the next multiple
 * of 64, and the file size. */
static void place_sections(layout *l)
{
    uint64_t pos = align64(RADM_HEADER_SIZE + (uint64_t)l->count * RADM_DIR_ENTRY_SIZE, &l->ok);
    for (uint32_t i = 0; i < l->count; i++) {
        pos = align64(pos, &l->ok);
        l->sec[i].offset = pos;
        pos = add_ok(pos, l->sec[i].size, &l->ok);
    }
    l->total = align64(pos, &l->ok);
}

/* TDIR's entries and DENS's tiles together: an entry holds its tile's offset. */
static void write_tiles(const radm_write_desc *desc, const layout *l, uint8_t *tdir, uint8_t *dens)
{
    int ok = 1; /* the same sums as dens_size, which found them in range */
    uint64_t at = 0;
    for (uint64_t t = 0; t < l->tiles; t++) {
        if (!desc->tile_blocks[t]) continue;
        uint32_t bytes = (uint32_t)tile_bytes(l, t);
        at = align64(at, &ok);
        wr64(tdir + t * RADM_TILE_ENTRY_SIZE, at);
        wr32(tdir + t * RADM_TILE_ENTRY_SIZE + 8, bytes);
        wr32(tdir + t * RADM_TILE_ENTRY_SIZE + 12, RADM_TILE_PRESENT);
        memcpy(dens + at, desc->tile_blocks[t], bytes);
        at += bytes;
    }
}

/* Each payload at its place; the extras, which the switch does not know, last. */
static void write_payloads(const radm_write_desc *desc, const layout *l, uint8_t *buf)
{
    const radm_meta *m = &desc->meta;
    const uint32_t n = m->patch_count, msize = m->matrix_size;
    const uint32_t ch = m->channel_count, nnz = l->nnz;
    const size_t tool_len = l->tool_len, opt_len = l->opt_len;
    const out_section *sec = l->sec;
    for (uint32_t i = 0; i < l->count; i++) {
        uint8_t *p = buf + sec[i].offset;
        switch (sec[i].type) {
        case RADM_SECTION_META: memcpy(p, m, RADM_META_SIZE); break;
        case RADM_SECTION_PTCH:
            if (n) memcpy(p, desc->patches, (size_t)sec[i].size);
            break;
        case RADM_SECTION_PERM:
            if (msize) memcpy(p, desc->perm, (size_t)sec[i].size);
            break;
        case RADM_SECTION_TDIR: write_tiles(desc, l, p, buf + sec[i + 1].offset); break; /* DENS follows TDIR */
        case RADM_SECTION_DENS: break;                                                   /* filled with TDIR */
        case RADM_SECTION_SPRS: {
            size_t rows = ((size_t)msize + 1) * 4;
            memcpy(p, desc->sparse_row_start, rows);
            if (nnz) {
                memcpy(p + rows, desc->sparse_col, (size_t)nnz * 4);
                memcpy(p + rows + (size_t)nnz * 4, desc->sparse_value, (size_t)nnz * 4 * ch);
            }
            break;
        }
        case RADM_SECTION_EMIT: {
            uint32_t k = desc->emitter_count;
            wr32(p + offsetof(radm_disk_emit, count), k);
            memcpy(p + sizeof(radm_disk_emit), desc->emitter_index, (size_t)k * 4);
            if (msize) memcpy(p + sizeof(radm_disk_emit) + (size_t)k * 4, desc->emitter_ff, (size_t)k * msize * 4);
            break;
        }
        case RADM_SECTION_RCVR: {
            const uint32_t rc = desc->receiver_count, e = desc->receiver_first[rc];
            wr32(p + offsetof(radm_disk_rcvr, count), rc);
            wr32(p + offsetof(radm_disk_rcvr, entries), e);
            wr32(p + offsetof(radm_disk_rcvr, subdiv), desc->receiver_subdiv);
            wr32(p + offsetof(radm_disk_rcvr, rays), desc->receiver_rays);
            wr32(p + offsetof(radm_disk_rcvr, scale), desc->receiver_scale);
            radm_encode_receivers(rc, desc->receiver_slot, desc->receiver_first, desc->receiver_patch,
                                  desc->receiver_weight, desc->receiver_scale, p + sizeof(radm_disk_rcvr));
            break;
        }
        case RADM_SECTION_PROV:
            wr32(p + RADM_PROV(tool_length), (uint32_t)tool_len);
            wr32(p + RADM_PROV(options_length), (uint32_t)opt_len);
            memcpy(p + RADM_PROV(scene_hash), desc->scene_hash, sizeof(((radm_disk_prov *)0)->scene_hash));
            memcpy(p + sizeof(radm_disk_prov), desc->tool_version, tool_len);
            if (opt_len) memcpy(p + sizeof(radm_disk_prov) + tool_len, desc->options, opt_len);
            break;
        case RADM_SECTION_STAT: memcpy(p, desc->stats, (size_t)sec[i].size); break;
        default: break;
        }
    }
    for (uint32_t i = 0; i < desc->extra_count; i++) {
        const out_section *s = &sec[l->count - desc->extra_count + i];
        if (s->size) memcpy(buf + s->offset, desc->extras[i].data, (size_t)s->size);
    }
}

/* The directory, then the header: each CRC covers bytes already final. */
static void write_directory_and_header(const layout *l, uint8_t *buf)
{
    const uint32_t count = l->count;
    uint8_t *dir = buf + RADM_HEADER_SIZE;
    for (uint32_t i = 0; i < count; i++) {
        uint8_t *e = dir + (size_t)i * RADM_DIR_ENTRY_SIZE;
        wr32(e + RADM_DIR(type), l->sec[i].type);
        wr32(e + RADM_DIR(flags), l->sec[i].flags);
        wr64(e + RADM_DIR(offset), l->sec[i].offset);
        wr64(e + RADM_DIR(size), l->sec[i].size);
        wr32(e + RADM_DIR(crc), radm_crc32(0, buf + l->sec[i].offset, (size_t)l->sec[i].size));
    }
    memcpy(buf + RADM_HDR(magic), radm_magic, RADM_MAGIC_SIZE);
    wr32(buf + RADM_HDR(version), RADM_FORMAT_VERSION);
    wr32(buf + RADM_HDR(section_count), count);
    wr64(buf + RADM_HDR(directory_offset), RADM_HEADER_SIZE);
    wr64(buf + RADM_HDR(file_size), l->total);
    wr32(buf + RADM_HDR(directory_crc), radm_crc32(0, dir, (size_t)count * RADM_DIR_ENTRY_SIZE));
    wr32(buf + RADM_HDR(header_crc), radm_crc32(0, buf, RADM_HDR(header_crc)));
}

/* Parses the finished bytes, so that no file radm_parse would refuse leaves
 * the writer. */
static radm_result check_output(const uint8_t *buf, uint64_t total, const radm_allocator *al, radm_error *err)
{
    radm_asset *check = radm_c_alloc_(al, sizeof *check);
    if (!check)
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, NULL, "radm_write_memory", UINT64_MAX, "no memory");
    radm_error perr = {0};
    radm_result r = radm_parse_with(buf, (size_t)total, al, check, &perr);
    radm_c_release_(al, check);
    if (r == RADM_ERROR_OUT_OF_MEMORY)
        return radm_error_set(err, r, NULL, "radm_write_memory", UINT64_MAX, "no memory to check the output");
    if (r != RADM_OK && r != RADM_ERROR_UNSUPPORTED)
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, NULL, perr.where, perr.offset,
                              "the description breaks the spec: %s", perr.message);
    /* UNSUPPORTED: an extra section the caller marked required; the bytes
     * are as asked (tests write such files on purpose). */
    return RADM_OK;
}

radm_result radm_write_memory(const radm_write_desc *desc, uint8_t **out, size_t *out_size, radm_error *err)
{
    return radm_write_memory_with(desc, NULL, out, out_size, err);
}

radm_result radm_write_memory_with(const radm_write_desc *desc, const radm_allocator *allocator, uint8_t **out,
                                   size_t *out_size, radm_error *err)
{
    if (!desc || !out || !out_size)
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, NULL, "radm_write_memory", UINT64_MAX,
                              "no description or no output");
    if (!radm_c_allocator_ok_(allocator))
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, NULL, "allocator", UINT64_MAX,
                              "give both alloc and release, or neither");
    *out = NULL;
    *out_size = 0;
    layout l;
    memset(&l, 0, sizeof l);
    l.ok = 1;
    l.shape.meta = desc->meta;
    l.tiles_edge = radm_tiles_per_edge(desc->meta.matrix_size, desc->meta.tile_size);
    l.tiles = (uint64_t)l.tiles_edge * l.tiles_edge;
    l.shape.padded_size = (uint32_t)(((uint64_t)desc->meta.matrix_size + 3) & ~(uint64_t)3);
    l.shape.tiles_x = l.shape.tiles_y = l.tiles_edge;
    radm_result r = check_desc(desc, l.tiles, err);
    if (r == RADM_OK) r = list_sections(desc, &l, err);
    if (r != RADM_OK) return r;

    place_sections(&l);
    if (!l.ok || l.total > (uint64_t)SIZE_MAX)
        return radm_error_set(err, RADM_ERROR_TOO_LARGE, NULL, "radm_write_memory", UINT64_MAX,
                              "the file would exceed the address space");
    uint8_t *buf = radm_c_alloc_(allocator, (size_t)l.total);
    if (!buf)
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, NULL, "radm_write_memory", UINT64_MAX,
                              "no memory for %llu bytes", (unsigned long long)l.total);
    memset(buf, 0, (size_t)l.total);
    write_payloads(desc, &l, buf);
    write_directory_and_header(&l, buf);
    r = check_output(buf, l.total, allocator, err);
    if (r != RADM_OK) {
        radm_c_release_(allocator, buf);
        return r;
    }
    *out = buf;
    *out_size = (size_t)l.total;
    return RADM_OK;
}

radm_result radm_write_file(const char *path, const radm_write_desc *desc, radm_error *err)
{
    return radm_write_file_with(path, desc, NULL, err);
}

radm_result radm_write_file_with(const char *path, const radm_write_desc *desc, const radm_allocator *allocator,
                                 radm_error *err)
{
    uint8_t *bytes = NULL;
    size_t size = 0;
    radm_result r = radm_write_memory_with(desc, allocator, &bytes, &size, err);
    if (r != RADM_OK) {
        if (err && !err->file[0] && path) snprintf(err->file, sizeof err->file, "%s", path);
        return r;
    }
    r = radm_write_file_atomic_with(path, allocator, bytes, size, err);
    radm_c_release_(allocator, bytes);
    return r;
}
