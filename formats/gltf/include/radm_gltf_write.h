/* radm_gltf_write.h: the RADM_radiosity_transfer glTF extension (spec:
 * formats/gltf/extension/RADM_radiosity_transfer/README.md): writing a baked
 * glTF that references its .radm, and reading the reference back. */
#ifndef RADM_GLTF_WRITE_H
#define RADM_GLTF_WRITE_H

#include <stdint.h>
#include "radm/container.h"
#include "radm/result.h"

#ifdef __cplusplus
extern "C" {
#endif

/* What the baked glTF records about its .radm. */
typedef struct radm_gltf_transfer_ref {
    const char *uri;       /* the .radm, relative to the output glTF's folder */
    uint64_t byte_length;  /* its size in bytes */
    uint8_t sha256[32];    /* SHA-256 of its bytes (radm_sha256_file) */
    float grid_origin[3];  /* metres, world space: corner of voxel (0,0,0) */
    float voxel_size;      /* metres, > 0 */
    uint32_t grid_dims[3]; /* voxels along x, y, z, each >= 1 */
    uint32_t patch_count;  /* patches in the .radm, >= 1 */
    const uint32_t *nodes; /* glTF node indices whose primitives took part */
    uint32_t node_count;
    /* Optional, .glb output only: the .radm's byte_length bytes. When set,
     * they are appended to the BIN chunk (8-byte aligned) and referenced by
     * a new bufferView instead of uri (uri may then be NULL). */
    const void *embed;
} radm_gltf_transfer_ref;

/* Writes out_path: the glTF at in_path unchanged (every property, unknown
 * extensions and Draco included; a .glb keeps its BIN chunk byte for byte)
 * plus the extension at the root `extensions` and its name in
 * extensionsUsed (never extensionsRequired). The output format follows
 * out_path's extension when it is .glb/.gltf and must match the input's
 * (a .gltf cannot gain a BIN chunk here). When out_path is in another folder,
 * the buffers' and images' files in the input's folder are copied beside it
 * under the same URIs (each atomically), so that the baked glTF reads nothing
 * outside its folder; a file outside the input's folder (allowed by the
 * policy's root, radm_gltf_limits.h) is referenced where it is. A file
 * already at a copy's place is kept when it has the same bytes, replaced
 * when the glTF being replaced at out_path names it, and otherwise refused
 * (RADM_ERROR_INVALID_ARGUMENT), as is one the input reads. The glTF is
 * written atomically (temporary file in the same folder, fsync, rename);
 * on failure the copies it made are removed. Same input gives the same
 * bytes. */
radm_result radm_gltf_write_baked(const char *in_path, const char *out_path, const radm_gltf_transfer_ref *ref,
                                  radm_error *err);

/* The checks radm_gltf_write_baked makes before it writes (the input's
 * schema and form, the copies' places), writing nothing: a bake calls it
 * before its work. */
radm_result radm_gltf_check_output(const char *in_path, const char *out_path, radm_error *err);

/* The extension as read back from a file. */
typedef struct radm_gltf_transfer_info {
    int present;          /* 1 when the root carries the extension */
    char uri[512];        /* as written (empty when bufferView is used) */
    char radm_path[1024]; /* uri resolved against the glTF's folder */
    int64_t buffer_view;  /* -1 when uri is used */
    uint64_t byte_length;
    char sha256[65]; /* lowercase hex as written (empty if invalid) */
    float grid_origin[3];
    float voxel_size;
    uint32_t grid_dims[3];
    uint32_t patch_count;
    uint32_t node_count;
} radm_gltf_transfer_info;

/* One problem: a JSON pointer into the glTF and a one-line message. */
typedef void (*radm_gltf_problem_fn)(void *user, const char *where, const char *message);

/* Reads path's JSON, checks it against the core-schema type rules the
 * importer relies on and the extension against its schema (types, ranges,
 * required properties, node indices in range, listed in extensionsUsed and
 * not extensionsRequired). Every problem goes to report (may be NULL).
 * Fills info (zeroed first; present = 0 when there is no extension). Returns
 * the number of problems; a file that cannot be read at all counts as one. */
int radm_gltf_check(const char *path, radm_gltf_transfer_info *info, radm_gltf_problem_fn report, void *user);

/* The bytes of the .radm a .glb embeds through the extension's bufferView
 * (malloc'd into *data; free it). RADM_ERROR_INVALID_ARGUMENT when the file
 * uses uri instead. */
radm_result radm_gltf_embedded_radm(const char *path, uint8_t **data, uint64_t *size, radm_error *err);

/* Every file the glTF at path reads or names: itself, its buffers' and
 * images' files (relative URIs resolved against its folder; data: and
 * embedded ones are not files) and the .radm its extension names. fn is
 * called once per file, the glTF first. */
typedef void (*radm_gltf_file_fn)(void *user, const char *file);
radm_result radm_gltf_files(const char *path, radm_gltf_file_fn fn, void *user, radm_error *err);

/* One problem of a glTF and .radm pair: the file it is in (the glTF or the
 * .radm), a place in it and a one-line message. */
typedef void (*radm_gltf_pair_fn)(void *user, const char *file, const char *where, const char *message);

/* The .radm's bytes (data, size; radm_name names them in messages) against
 * what the extension in info says: byteLength, sha256, a valid container,
 * patchCount, gridDims, gridOrigin and voxelSize. Every problem to report
 * (may be NULL); returns their number. */
int radm_gltf_check_radm(const char *gltf_path, const radm_gltf_transfer_info *info, const char *radm_name,
                         const uint8_t *data, uint64_t size, radm_gltf_pair_fn report, void *user);

/* The .radm's bytes as the extension names them: the glb's buffer view
 * (*embedded, malloc'd; bytes views it) or the file (its size compared with
 * byteLength before it is read, so a huge file is never read). The caller
 * releases with radm_gltf_release_radm. */
radm_result radm_gltf_read_radm(const char *gltf_path, const radm_gltf_transfer_info *info, radm_file_bytes *bytes,
                                uint8_t **embedded, radm_error *err);
void radm_gltf_release_radm(radm_file_bytes *bytes, uint8_t *embedded);

/* What every reader of a baked scene does before using it, the checks of
 * `radm validate` stopping at the first problem: the glTF's schema and
 * extension rules (radm_gltf_check), the .radm read (radm_gltf_read_radm)
 * and checked against the extension (radm_gltf_check_radm), then parsed
 * into *asset (which views *bytes). RADM_ERROR_SCENE with the file and the
 * place of the first problem; on failure nothing is held. */
radm_result radm_gltf_open_radm(const char *gltf_path, radm_gltf_transfer_info *info, radm_file_bytes *bytes,
                                uint8_t **embedded, radm_asset *asset, radm_error *err);

#ifdef __cplusplus
}
#endif
#endif
