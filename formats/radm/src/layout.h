/* layout.h (internal to radm_container): the byte layout of the records that
 * have no public struct, as structs whose offsetof() the reader and the writer
 * both use, so a field's place is written down once, beside SPEC.md's table.
 * The structs are never read or written whole: every field goes through the
 * little-endian rd/wr helpers. The records with a public struct (radm_meta,
 * radm_patch, radm_tile_entry, radm_stat) are checked against their sizes
 * here too. */
#ifndef RADM_LAYOUT_H
#define RADM_LAYOUT_H

#include <stddef.h>
#include <stdint.h>

#include "radm/container.h"

/* The file header [3]: 64 bytes at offset 0. */
typedef struct radm_disk_header {
    uint8_t magic[RADM_MAGIC_SIZE];
    uint32_t version;
    uint32_t flags; /* reserved, 0 */
    uint32_t section_count;
    uint32_t reserved0; /* 0 */
    uint64_t directory_offset;
    uint64_t file_size;
    uint32_t directory_crc;
    uint8_t reserved1[16]; /* 0 */
    uint32_t header_crc;   /* of bytes 0 .. offsetof(header_crc) - 1 */
} radm_disk_header;

/* One section directory entry [4.1]: 32 bytes. */
typedef struct radm_disk_dir_entry {
    uint32_t type;
    uint32_t flags;
    uint64_t offset;
    uint64_t size;
    uint32_t crc;
    uint32_t reserved; /* 0 */
} radm_disk_dir_entry;

/* The head of PROV [12.1]; the tool version and the options follow. */
typedef struct radm_disk_prov {
    uint32_t tool_length;
    uint32_t options_length;
    uint8_t scene_hash[32];
} radm_disk_prov;

/* The head of EMIT [11]; the indices and the form factors follow. */
typedef struct radm_disk_emit {
    uint32_t count;
    uint32_t reserved; /* 0 */
} radm_disk_emit;

/* The head of RCVR [11a]; the receivers' byte stream (varints) follows. */
typedef struct radm_disk_rcvr {
    uint32_t count;
    uint32_t entries;
    uint32_t subdiv;
    uint32_t rays;
    uint32_t scale;       /* a weight is code / scale */
    uint32_t reserved[3]; /* 0 */
} radm_disk_rcvr;

#define RADM_HDR(field)  offsetof(radm_disk_header, field)
#define RADM_DIR(field)  offsetof(radm_disk_dir_entry, field)
#define RADM_PROV(field) offsetof(radm_disk_prov, field)
#define RADM_TILE(field) offsetof(radm_tile_entry, field)
#define RADM_STAT(field) offsetof(radm_stat, field)

_Static_assert(sizeof(radm_disk_header) == RADM_HEADER_SIZE && RADM_HDR(header_crc) == 60, "SPEC.md 3");
_Static_assert(sizeof(radm_disk_dir_entry) == RADM_DIR_ENTRY_SIZE, "SPEC.md 4.1");
_Static_assert(sizeof(radm_disk_prov) == 40, "SPEC.md 12.1");
_Static_assert(sizeof(radm_disk_emit) == 8, "SPEC.md 11");
_Static_assert(sizeof(radm_disk_rcvr) == 32, "SPEC.md 11a");
_Static_assert(sizeof(radm_meta) == RADM_META_SIZE, "SPEC.md 5");
_Static_assert(sizeof(radm_patch) == RADM_PATCH_SIZE, "SPEC.md 6.1");
_Static_assert(sizeof(radm_tile_entry) == RADM_TILE_ENTRY_SIZE, "SPEC.md 8.3");
_Static_assert(sizeof(radm_stat) == RADM_STAT_SIZE && RADM_STAT(value) == 24, "SPEC.md 12.2");

#endif
