/* radm_gltf_write_baked and the extension checks: round trips (.gltf with
 * external files written to another folder, .glb, Draco), the extension
 * read back, deterministic bytes, and radm_validate_gltf accepting a real
 * .radm and rejecting a missing, resized, altered or disagreeing one. Leaves
 * baked/cornell-baked.gltf and baked/box-baked.glb for the Khronos
 * validator test (gltf_write_validator). */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include "check.h"
#include "gltf_cli.h"
#include "radm/container.h"
#include "radm_gltf_write.h"
#include "radm_gltf_import.h"
#include "radm_sha256.h"
#include "slurp.h"

#define ASSIMP "/usr/share/assimp/models/glTF2/"


static radm_scene *load(const char *path)
{
    radm_scene_load_options opts = {0};
    opts.quiet = 1;
    radm_scene *s = NULL;
    radm_error err = {0};
    if (radm_scene_load(path, &opts, &s, &err) != RADM_OK) CHECK_MSG(0, "%s: %s: %s", path, err.where, err.message);
    return s;
}

/* A small valid .radm: 2 patches in a 2x1x1 grid of 0.5 m voxels. */
static int write_radm(const char *path, uint32_t *patch_count, float origin[3], float *voxel, uint32_t dims[3])
{
    radm_write_desc d;
    memset(&d, 0, sizeof d);
    radm_meta *m = &d.meta;
    m->patch_count = 2;
    m->matrix_size = 2;
    m->channel_count = 1;
    m->bounces = 1;
    m->feed = RADM_FEED_EMISSION;
    m->split = RADM_SPLIT_ZERO;
    m->dense_codec = RADM_CODEC_BC1;
    m->tile_size = 4;
    m->bc1_decoder = 1;
    m->voxel_size = 0.5f;
    m->grid_origin[0] = -0.5f;
    m->grid_origin[1] = -0.25f;
    m->grid_origin[2] = 0.0f;
    m->grid_dims[0] = 2;
    m->grid_dims[1] = 1;
    m->grid_dims[2] = 1;
    m->bounds_min[0] = -0.5f;
    m->bounds_max[0] = 0.5f;
    m->bounds_max[1] = 0.25f;
    m->bounds_max[2] = 0.5f;
    m->channel[0].vmax = 1.0f;
    m->channel[0].log_range = 8.0f;
    radm_patch patches[2];
    memset(patches, 0, sizeof patches);
    patches[0].voxel[0] = 0;
    patches[0].axis = RADM_AXIS_POS_Y;
    patches[0].flags = RADM_PATCH_IN_MATRIX;
    patches[1].voxel[0] = 1;
    patches[1].axis = RADM_AXIS_POS_Y;
    patches[1].flags = RADM_PATCH_IN_MATRIX;
    for (int p = 0; p < 2; p++) {
        for (int c = 0; c < 3; c++) patches[p].albedo[c] = 0.5f;
        /* Whole faces: the point is the face centre, the area the face's. */
        radm_patch_center(m, &patches[p], patches[p].point);
        patches[p].area = m->voxel_size * m->voxel_size;
    }
    uint32_t perm[2] = {0, 1};
    static uint8_t block[8];
    const uint8_t *tiles[1] = {block};
    d.patches = patches;
    d.perm = perm;
    d.tile_blocks = tiles;
    radm_error err = {0};
    radm_result r = radm_write_file(path, &d, &err);
    CHECK_MSG(r == RADM_OK, "radm_write_file: %s: %s", err.where, err.message);
    *patch_count = m->patch_count;
    memcpy(origin, m->grid_origin, sizeof m->grid_origin);
    *voxel = m->voxel_size;
    memcpy(dims, m->grid_dims, sizeof m->grid_dims);
    return r == RADM_OK;
}

typedef struct problems {
    int count;
    char first_where[256];
    char all[4096];
} problems;

static void collect(void *user, const char *file, const char *where, const char *message)
{
    problems *p = user;
    if (!p->count) snprintf(p->first_where, sizeof p->first_where, "%s", where);
    size_t n = strlen(p->all);
    snprintf(p->all + n, sizeof p->all - n, "%s: %s: %s\n", file, where, message);
    p->count++;
}

static int validate(const char *path, problems *p)
{
    memset(p, 0, sizeof *p);
    return radm_validate_gltf(path, collect, p);
}

static radm_gltf_transfer_ref make_ref(const char *radm_path, const char *uri, const uint32_t *nodes, uint32_t n)
{
    radm_gltf_transfer_ref ref;
    memset(&ref, 0, sizeof ref);
    ref.uri = uri;
    radm_error err = {0};
    CHECK(radm_sha256_file(radm_path, ref.sha256, &ref.byte_length, &err) == RADM_OK);
    ref.nodes = nodes;
    ref.node_count = n;
    return ref;
}

static void test_box_gltf_to_other_folder(void)
{
    mkdir("baked", 0755);
    mkdir("baked/sub", 0755);
    uint32_t patches, dims[3];
    float origin[3], voxel;
    if (!write_radm("baked/sub/box.radm", &patches, origin, &voxel, dims)) return;
    uint32_t nodes[1] = {0};
    radm_gltf_transfer_ref ref = make_ref("baked/sub/box.radm", "sub/box.radm", nodes, 1);
    ref.patch_count = patches;
    memcpy(ref.grid_origin, origin, sizeof origin);
    ref.voxel_size = voxel;
    memcpy(ref.grid_dims, dims, sizeof ref.grid_dims);
    radm_error err = {0};
    /* External .bin and .png are copied beside the output, URIs unchanged. */
    radm_result r =
        radm_gltf_write_baked(ASSIMP "BoxTextured-glTF/BoxTextured.gltf", "baked/box-baked.gltf", &ref, &err);
    CHECK_MSG(r == RADM_OK, "%s: %s", err.file, err.message);
    radm_scene *a = load(ASSIMP "BoxTextured-glTF/BoxTextured.gltf");
    radm_scene *b = load("baked/box-baked.gltf");
    if (a && b) {
        CHECK_EQ_INT(b->triangle_count, a->triangle_count);
        CHECK(memcmp(a->positions, b->positions, (size_t)a->triangle_count * 9 * sizeof(float)) == 0);
        CHECK_EQ_INT(b->texture_count, 1);
    }
    radm_scene_free(a);
    radm_scene_free(b);

    radm_gltf_transfer_info info;
    problems p;
    memset(&p, 0, sizeof p);
    CHECK_EQ_INT(radm_gltf_check("baked/box-baked.gltf", &info, NULL, NULL), 0);
    CHECK_EQ_INT(info.present, 1);
    CHECK_EQ_STR(info.uri, "sub/box.radm");
    CHECK_EQ_INT(info.patch_count, 2);
    CHECK_EQ_INT(info.grid_dims[0], 2);
    CHECK_NEAR(info.voxel_size, 0.5, 0);
    CHECK_EQ_INT(info.node_count, 1);
    char hex[65];
    radm_sha256_hex(ref.sha256, hex);
    CHECK_EQ_STR(info.sha256, hex);
    CHECK_MSG(validate("baked/box-baked.gltf", &p) == 0, "%s", p.all);

    /* Deterministic: the same call again gives the same bytes. */
    r = radm_gltf_write_baked(ASSIMP "BoxTextured-glTF/BoxTextured.gltf", "baked/box-baked2.gltf", &ref, &err);
    CHECK(r == RADM_OK);
    size_t n1 = 0, n2 = 0;
    unsigned char *x = radm_test_slurp("baked/box-baked.gltf", &n1), *y = radm_test_slurp("baked/box-baked2.gltf", &n2);
    CHECK(x && y && n1 == n2 && memcmp(x, y, n1) == 0);
    CHECK(x && strstr((char *)x, "\"../") == NULL); /* nothing outside its folder */
    CHECK(x && strstr((char *)x, "\"BoxTextured0.bin\"") != NULL && strstr((char *)x, "\"CesiumLogoFlat.png\""));
    size_t nb = 0, ni = 0;
    unsigned char *copy = radm_test_slurp("baked/BoxTextured0.bin", &nb),
                  *orig = radm_test_slurp(ASSIMP "BoxTextured-glTF/BoxTextured0.bin", &ni);
    CHECK(copy && orig && nb == ni && memcmp(copy, orig, nb) == 0);
    free(copy);
    free(orig);
    copy = radm_test_slurp("baked/CesiumLogoFlat.png", &nb);
    CHECK(copy != NULL && nb > 0);
    free(copy);
    CHECK(x && strstr((char *)x, "extensionsRequired") == NULL);
    free(x);
    free(y);

    /* The .radm changed, resized, disagreeing, or moved away: rejected. */
    unsigned char *radm = radm_test_slurp("baked/sub/box.radm", &n1);
    FILE *f = fopen("baked/sub/box.radm", "r+b");
    fseek(f, 100, SEEK_SET);
    fputc(radm[100] ^ 1, f);
    fclose(f);
    CHECK(validate("baked/box-baked.gltf", &p) >= 1);
    CHECK_MSG(strstr(p.all, "/extensions/RADM_radiosity_transfer/sha256") != NULL, "%s", p.all);
    f = fopen("baked/sub/box.radm", "wb");
    fwrite(radm, 1, n1 - 8, f);
    fclose(f);
    CHECK(validate("baked/box-baked.gltf", &p) >= 1);
    CHECK_MSG(strstr(p.all, "byteLength") != NULL, "%s", p.all);
    f = fopen("baked/sub/box.radm", "wb");
    fwrite(radm, 1, n1, f);
    fclose(f);
    CHECK_MSG(validate("baked/box-baked.gltf", &p) == 0, "%s", p.all);
    free(radm);

    ref.patch_count = 3;
    ref.grid_dims[1] = 7;
    r = radm_gltf_write_baked(ASSIMP "BoxTextured-glTF/BoxTextured.gltf", "baked/box-wrong.gltf", &ref, &err);
    CHECK(r == RADM_OK);
    CHECK_EQ_INT(validate("baked/box-wrong.gltf", &p), 2);
    CHECK_MSG(strstr(p.all, "/patchCount") && strstr(p.all, "/gridDims/1"), "%s", p.all);

    CHECK(rename("baked/sub/box.radm", "baked/sub/box-moved.radm") == 0);
    CHECK(validate("baked/box-baked.gltf", &p) >= 1);
    CHECK_EQ_STR(p.first_where, "/extensions/RADM_radiosity_transfer/uri");
    CHECK(rename("baked/sub/box-moved.radm", "baked/sub/box.radm") == 0);
}

static void test_glb_keeps_bin_chunk(void)
{
    uint32_t patches, dims[3];
    float origin[3], voxel;
    if (!write_radm("baked/box.radm", &patches, origin, &voxel, dims)) return;
    uint32_t nodes[1] = {0};
    radm_gltf_transfer_ref ref = make_ref("baked/box.radm", "box.radm", nodes, 1);
    ref.patch_count = patches;
    memcpy(ref.grid_origin, origin, sizeof origin);
    ref.voxel_size = voxel;
    memcpy(ref.grid_dims, dims, sizeof ref.grid_dims);
    radm_error err = {0};
    const char *in = ASSIMP "BoxTextured-glTF-Binary/BoxTextured.glb";
    CHECK(radm_gltf_write_baked(in, "baked/box-baked.glb", &ref, &err) == RADM_OK);
    /* The BIN chunk (the last chunk) is byte-identical. */
    size_t na = 0, nb = 0;
    unsigned char *a = radm_test_slurp(in, &na), *b = radm_test_slurp("baked/box-baked.glb", &nb);
    if (a && b && na > 20 && nb > 20) {
        uint32_t ja, jb;
        memcpy(&ja, a + 12, 4);
        memcpy(&jb, b + 12, 4);
        CHECK(na - 20 - ja == nb - 20 - jb);
        CHECK(memcmp(a + 20 + ja, b + 20 + jb, na - 20 - ja) == 0);
        uint32_t total;
        memcpy(&total, b + 8, 4);
        CHECK_EQ_INT(total, nb);
    }
    free(a);
    free(b);
    radm_scene *s = load("baked/box-baked.glb");
    if (s) CHECK_EQ_INT(s->triangle_count, 12);
    radm_scene_free(s);
    problems p;
    CHECK_MSG(validate("baked/box-baked.glb", &p) == 0, "%s", p.all);
    /* The .radm embedded in the BIN chunk through a bufferView. */
    size_t rn = 0;
    unsigned char *radm = radm_test_slurp("baked/box.radm", &rn);
    radm_gltf_transfer_ref emb = ref;
    emb.uri = NULL;
    emb.embed = radm;
    CHECK(radm_gltf_write_baked(in, "baked/box-embedded.glb", &emb, &err) == RADM_OK);
    radm_gltf_transfer_info info;
    CHECK_EQ_INT(radm_gltf_check("baked/box-embedded.glb", &info, NULL, NULL), 0);
    CHECK(info.buffer_view >= 0);
    CHECK_EQ_STR(info.uri, "");
    uint8_t *back = NULL;
    uint64_t back_n = 0;
    CHECK(radm_gltf_embedded_radm("baked/box-embedded.glb", &back, &back_n, &err) == RADM_OK);
    CHECK(back && back_n == rn && memcmp(back, radm, rn) == 0);
    free(back);
    CHECK_MSG(validate("baked/box-embedded.glb", &p) == 0, "%s", p.all);
    s = load("baked/box-embedded.glb");
    if (s) CHECK_EQ_INT(s->triangle_count, 12);
    radm_scene_free(s);
    emb.sha256[0] ^= 1;
    CHECK(radm_gltf_write_baked(in, "baked/box-embedded-bad.glb", &emb, &err) == RADM_OK);
    CHECK(validate("baked/box-embedded-bad.glb", &p) == 1);
    CHECK_EQ_STR(p.first_where, "/extensions/RADM_radiosity_transfer/sha256");
    /* A .glb input becomes a .gltf when asked: its BIN chunk is OUT-stem.bin,
     * byte for byte; the same triangles, valid. Only a .glb embeds. */
    memset(&err, 0, sizeof err);
    CHECK(radm_gltf_write_baked(in, "baked/box-baked-as.gltf", &ref, &err) == RADM_OK);
    size_t gn = 0, bn = 0;
    unsigned char *glb = radm_test_slurp(in, &gn), *bin = radm_test_slurp("baked/box-baked-as.bin", &bn);
    CHECK(glb && bin && gn > 28);
    if (glb && bin && gn > 28) {
        uint32_t jl, bl;
        memcpy(&jl, glb + 12, 4);
        memcpy(&bl, glb + 20 + jl, 4);
        CHECK(bn <= bl && memcmp(bin, glb + 28 + jl, bn) == 0);
    }
    free(glb);
    free(bin);
    s = load("baked/box-baked-as.gltf");
    if (s) CHECK_EQ_INT(s->triangle_count, 12);
    radm_scene_free(s);
    CHECK_MSG(validate("baked/box-baked-as.gltf", &p) == 0, "%s", p.all);
    memset(&err, 0, sizeof err);
    CHECK(radm_gltf_write_baked(in, "baked/box-embedded-as.gltf", &emb, &err) == RADM_ERROR_INVALID_ARGUMENT);
    CHECK(strstr(err.message, "only a .glb") != NULL);
    free(radm);
}

static void test_draco_and_unknown_extensions_kept(void)
{
    uint32_t patches, dims[3];
    float origin[3], voxel;
    if (!write_radm("baked/engine.radm", &patches, origin, &voxel, dims)) return;
    uint32_t nodes[3] = {0, 1, 2};
    radm_gltf_transfer_ref ref = make_ref("baked/engine.radm", "engine.radm", nodes, 3);
    ref.patch_count = patches;
    memcpy(ref.grid_origin, origin, sizeof origin);
    ref.voxel_size = voxel;
    memcpy(ref.grid_dims, dims, sizeof ref.grid_dims);
    radm_error err = {0};
    CHECK(radm_gltf_write_baked(ASSIMP "draco/2CylinderEngine.gltf", "baked/engine-baked.gltf", &ref, &err) == RADM_OK);
    radm_scene *a = load(ASSIMP "draco/2CylinderEngine.gltf");
    radm_scene *b = load("baked/engine-baked.gltf");
    if (a && b) CHECK_EQ_INT(b->triangle_count, a->triangle_count);
    radm_scene_free(a);
    radm_scene_free(b);
    size_t n = 0;
    char *text = (char *)radm_test_slurp("baked/engine-baked.gltf", &n);
    CHECK(text && strstr(text, "\"KHR_draco_mesh_compression\"") != NULL);
    free(text);

    /* Grid numbers are written as the shortest decimals of the floats. */
    ref.voxel_size = 0.04f;
    ref.node_count = 1;
    CHECK(radm_gltf_write_baked(ASSIMP "BoxTextured-glTF-Binary/BoxTextured.glb", "baked/short.glb", &ref, &err) ==
          RADM_OK);
    text = (char *)radm_test_slurp("baked/short.glb", &n);
    CHECK(text && strstr(text + 20, "\"voxelSize\":0.04,") != NULL);
    free(text);
    ref.voxel_size = voxel;
    ref.node_count = 3;

    /* An unknown extension and extras pass through untouched. */
    const char *custom =
        "{\"asset\":{\"version\":\"2.0\",\"extras\":{\"k\":[1,2.5,\"x\"]}},"
        "\"extensionsUsed\":[\"VENDOR_thing\"],\"extensions\":{\"VENDOR_thing\":{\"a\":1}},"
        "\"scenes\":[{\"nodes\":[0]}],\"nodes\":[{\"name\":\"n\",\"extensions\":{\"VENDOR_thing\":{\"b\":0.1}}}]}";
    FILE *f = fopen("baked/custom.gltf", "wb");
    fputs(custom, f);
    fclose(f);
    uint32_t node0 = 0;
    ref.nodes = &node0;
    ref.node_count = 1;
    CHECK(radm_gltf_write_baked("baked/custom.gltf", "baked/custom-baked.gltf", &ref, &err) == RADM_OK);
    text = (char *)radm_test_slurp("baked/custom-baked.gltf", &n);
    CHECK(text && strstr(text, "\"VENDOR_thing\": {\n      \"a\": 1") != NULL);
    CHECK(text && strstr(text, "\"b\": 0.1") != NULL);
    CHECK(text && strstr(text, "2.5") != NULL);
    free(text);
    /* A node index past the file's nodes is refused. */
    uint32_t bad = 5;
    ref.nodes = &bad;
    memset(&err, 0, sizeof err);
    CHECK(radm_gltf_write_baked("baked/custom.gltf", "baked/custom-bad.gltf", &ref, &err) ==
          RADM_ERROR_INVALID_ARGUMENT);
}

static void test_extension_schema_rules(void)
{
#define EXT_BASE "{\"asset\":{\"version\":\"2.0\"},\"scenes\":[{\"nodes\":[0]}],\"nodes\":[{}],%s}"
    struct {
        const char *body;
        const char *where;
    } cases[] = {
        {"\"extensionsUsed\":[\"RADM_radiosity_transfer\"],\"extensions\":{\"RADM_radiosity_transfer\":{\"uri\":\"a.radm\","
         "\"byteLength\":0,\"sha256\":\"00\",\"gridOrigin\":[0,0],\"voxelSize\":-1,\"gridDims\":[1,1,0],"
         "\"patchCount\":0,\"nodes\":[3]}}",
         "/extensions/RADM_radiosity_transfer"},
        {"\"extensions\":{\"RADM_radiosity_transfer\":{}}", "/extensionsUsed"},
        {"\"extensionsUsed\":[\"RADM_radiosity_transfer\"],\"extensionsRequired\":[\"RADM_radiosity_transfer\"],"
         "\"extensions\":{\"RADM_radiosity_transfer\":{}}",
         "/extensionsRequired"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        char j[2048];
        snprintf(j, sizeof j, EXT_BASE, cases[i].body);
        FILE *f = fopen("baked/ext.gltf", "wb");
        fputs(j, f);
        fclose(f);
        problems p;
        memset(&p, 0, sizeof p);
        int n = radm_validate_gltf("baked/ext.gltf", collect, &p);
        CHECK_MSG(n >= 1 && strstr(p.all, cases[i].where) != NULL, "case %zu: %d problems\n%s", i, n, p.all);
        if (i == 0) {
            /* Every rule broken is reported, not only the first. */
            const char *want[] = {"/byteLength", "/sha256",     "/gridOrigin", "/voxelSize",
                                  "/gridDims/2", "/patchCount", "/nodes/0"};
            for (size_t k = 0; k < sizeof want / sizeof want[0]; k++)
                CHECK_MSG(strstr(p.all, want[k]) != NULL, "missing %s in\n%s", want[k], p.all);
        }
    }
}

/* The baked Cornell box, for the Khronos validator test. */
static void test_cornell_baked(void)
{
    const char *in = RADM_SOURCE_ROOT "/examples/cornell/cornell.gltf";
    FILE *f = fopen(in, "rb");
    if (!f) {
        printf("cornell: %s absent; skipped\n", in);
        return;
    }
    fclose(f);
    uint32_t patches, dims[3];
    float origin[3], voxel;
    if (!write_radm("baked/cornell-baked.radm", &patches, origin, &voxel, dims)) return;
    uint32_t nodes[1] = {0};
    radm_gltf_transfer_ref ref = make_ref("baked/cornell-baked.radm", "cornell-baked.radm", nodes, 1);
    ref.patch_count = patches;
    memcpy(ref.grid_origin, origin, sizeof origin);
    ref.voxel_size = voxel;
    memcpy(ref.grid_dims, dims, sizeof ref.grid_dims);
    radm_error err = {0};
    CHECK_MSG(radm_gltf_write_baked(in, "baked/cornell-baked.gltf", &ref, &err) == RADM_OK, "%s", err.message);
    radm_scene *a = load(in), *b = load("baked/cornell-baked.gltf");
    if (a && b) {
        CHECK_EQ_INT(b->triangle_count, a->triangle_count);
        CHECK(memcmp(a->positions, b->positions, (size_t)a->triangle_count * 9 * sizeof(float)) == 0);
    }
    radm_scene_free(a);
    radm_scene_free(b);
    problems p;
    CHECK_MSG(validate("baked/cornell-baked.gltf", &p) == 0, "%s", p.all);
}

RADM_TESTS(test_box_gltf_to_other_folder, test_glb_keeps_bin_chunk, test_draco_and_unknown_extensions_kept,
           test_extension_schema_rules, test_cornell_baked)
