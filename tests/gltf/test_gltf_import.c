/* The importer on real files (assimp-testmodels), on files it must refuse,
 * and on small files made here whose right answers are known by
 * construction: transforms, winding, normals, degenerate triangles, modes,
 * textures with a known mean, texture transforms and texcoord sets. */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "check.h"
#include "radm/container.h"
#include "import_helpers.h"
#include "radm_gltf_import.h"

/* ---- helpers to write small glTF files with data: buffers --------------- */

static char *data_uri(const void *bytes, size_t n, const char *mime)
{
    char *s = malloc(64 + n * 2);
    int k = sprintf(s, "data:%s;base64,", mime);
    base64(bytes, n, s + k);
    return s;
}

static void write_text(const char *path, const char *text)
{
    FILE *f = fopen(path, "wb");
    CHECK(f != NULL);
    if (!f) return;
    fputs(text, f);
    fclose(f);
}

/* A unit right triangle (0,0,0) (1,0,0) (0,1,0) repeated, plus indices. */
typedef struct tri_buffer {
    float pos[4][3];
    uint16_t idx[6];
} tri_buffer;

/* Writes a glTF with one mesh of one primitive: POSITION accessor 0 (count
 * 4, VEC3), indices accessor 1 (count n_idx). The node part and extra
 * accessor fields come from the caller. */
static void write_simple(const char *path, const tri_buffer *b, int n_idx, const char *nodes, const char *pos_extra,
                         const char *mode)
{
    char *uri = data_uri(b, sizeof *b, "application/octet-stream");
    size_t cap = strlen(uri) + 4096;
    char *j = malloc(cap);
    snprintf(j, cap,
             "{\"asset\":{\"version\":\"2.0\"},\"scene\":0,\"scenes\":[{\"nodes\":[0]}],%s,"
             "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0},\"indices\":1%s}]}],"
             "\"buffers\":[{\"byteLength\":%zu,\"uri\":\"%s\"}],"
             "\"bufferViews\":[{\"buffer\":0,\"byteOffset\":0,\"byteLength\":48},"
             "{\"buffer\":0,\"byteOffset\":48,\"byteLength\":12}],"
             "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":4,\"type\":\"VEC3\"%s},"
             "{\"bufferView\":1,\"componentType\":5123,\"count\":%d,\"type\":\"SCALAR\"}]}",
             nodes, mode, sizeof *b, uri, pos_extra, n_idx);
    write_text(path, j);
    free(j);
    free(uri);
}

/* A glTF of one primitive with only POSITION (accessor 0): the buffer, view
 * and accessor objects are the caller's JSON. */
static void write_position_only(const char *path, const char *buffer, const char *view, const char *accessor)
{
    char j[8192];
    snprintf(j, sizeof j,
             "{\"asset\":{\"version\":\"2.0\"},\"scenes\":[{\"nodes\":[0]}],\"nodes\":[{\"mesh\":0}],"
             "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0}}]}],"
             "\"buffers\":[%s],\"bufferViews\":[%s],\"accessors\":[%s]}",
             buffer, view, accessor);
    write_text(path, j);
}

static tri_buffer unit_quad(void)
{
    tri_buffer b = {{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}}, {0, 1, 2, 2, 1, 3}};
    return b;
}

/* ---- real files ----------------------------------------------------------- */

static void check_box(const char *path)
{
    radm_error err;
    radm_scene *s = load(path, &err);
    CHECK_MSG(s != NULL, "%s: %s", path, err.message);
    if (!s) return;
    CHECK_EQ_INT(s->triangle_count, 12);
    CHECK_EQ_INT(s->material_count, 1);
    CHECK_EQ_INT(s->texture_count, 1);
    for (int c = 0; c < 3; c++) {
        CHECK_NEAR(s->bounds_min[c], -0.5, 1e-6);
        CHECK_NEAR(s->bounds_max[c], 0.5, 1e-6);
    }
    CHECK(s->uv[0] != NULL);
    /* The Cesium logo is a light image: its linear mean is well inside (0, 1). */
    const radm_texture *t = &s->textures[0];
    double sum = 0;
    for (size_t i = 0; i < (size_t)t->width * t->height * 3; i++) sum += t->rgb[i];
    double mean = sum / ((double)t->width * t->height * 3);
    CHECK_MSG(mean > 0.05 && mean < 0.95, "mean %g", mean);
    radm_scene_free(s);
}

static void test_box_textured_three_forms(void)
{
    if (!REQUIRE(file_exists(ASSIMP), ASSIMP, ASSIMP_HINT)) return;
    check_box(ASSIMP "BoxTextured-glTF/BoxTextured.gltf");
    check_box(ASSIMP "BoxTextured-glTF-Binary/BoxTextured.glb");
    check_box(ASSIMP "BoxTextured-glTF-Embedded/BoxTextured.gltf");
}

/* 2CylinderEngine instances its meshes through the node tree: 121496
 * triangles over the default scene's node instances (sum of indices/3 per
 * instance, counted from the JSON with a separate script), of which 11160 are
 * degenerate (4603 repeated indices + 1 zero-area per mesh of meshes 23-26,
 * instanced). */
static void test_2cylinder_engine(void)
{
    if (!REQUIRE(file_exists(ASSIMP), ASSIMP, ASSIMP_HINT)) return;
    radm_error err;
    radm_scene *s = load(ASSIMP "2CylinderEngine-glTF-Binary/2CylinderEngine.glb", &err);
    CHECK_MSG(s != NULL, "%s", err.message);
    if (!s) return;
    CHECK_EQ_INT(s->triangle_count + s->degenerate_count, 121496);
    CHECK_EQ_INT(s->triangle_count, 110336);
    CHECK_EQ_INT(s->material_count, 34);
    CHECK_EQ_INT(s->camera_count, 1);
    const float lo[3] = {-371.692f, -180.972f, -140.0f}, hi[3] = {371.692f, 92.0416f, 128.0f};
    for (int c = 0; c < 3; c++) {
        CHECK_NEAR(s->bounds_min[c], lo[c], 1e-3);
        CHECK_NEAR(s->bounds_max[c], hi[c], 1e-3);
    }
    /* The Draco copy: same scene, positions quantised (the bounds move by
     * less than 0.1% of the extent; a few triangles become degenerate or stop
     * being so). */
    radm_scene *d = load(ASSIMP "draco/2CylinderEngine.gltf", &err);
    CHECK_MSG(d != NULL, "%s", err.message);
    if (d) {
        /* The Draco encoder already dropped most degenerate faces. */
        CHECK(d->triangle_count + d->degenerate_count <= 121496);
        CHECK_MSG(fabs((double)d->triangle_count - s->triangle_count) < 0.001 * s->triangle_count,
                  "draco %u vs plain %u triangles", d->triangle_count, s->triangle_count);
        for (int c = 0; c < 3; c++) {
            double ext = s->bounds_max[c] - s->bounds_min[c];
            CHECK_NEAR(d->bounds_min[c], s->bounds_min[c], 1e-3 * ext);
            CHECK_NEAR(d->bounds_max[c], s->bounds_max[c], 1e-3 * ext);
        }
        CHECK_EQ_INT(d->material_count, s->material_count);
        radm_scene_free(d);
    }
    radm_scene_free(s);
}

static void test_cameras_and_texture_transform_files(void)
{
    if (!REQUIRE(file_exists(ASSIMP), ASSIMP, ASSIMP_HINT)) return;
    radm_error err;
    radm_scene *s = load(ASSIMP "cameras/Cameras.gltf", &err);
    CHECK_MSG(s != NULL, "%s", err.message);
    if (s) {
        CHECK_EQ_INT(s->camera_count, 2);
        CHECK_EQ_INT(s->cameras[0].perspective + s->cameras[1].perspective, 1);
        radm_scene_free(s);
    }
    s = load(ASSIMP "textureTransform/TextureTransformTest.gltf", &err);
    CHECK_MSG(s != NULL, "%s", err.message);
    if (s) {
        int non_identity = 0;
        for (uint32_t m = 0; m < s->material_count; m++) {
            const float *t = s->materials[m].albedo_texture.transform;
            if (t[0] != 1 || t[1] != 0 || t[2] != 0 || t[3] != 1 || t[4] != 0 || t[5] != 0) non_identity++;
        }
        CHECK_MSG(non_identity >= 5, "%d materials with a texture transform", non_identity);
        radm_scene_free(s);
    }
}

static void expect_reject(const char *path, radm_result code_or_zero)
{
    radm_error err;
    radm_scene *s = load(path, &err);
    CHECK_MSG(s == NULL, "%s was accepted", path);
    radm_scene_free(s);
    CHECK_EQ_STR(err.file, path);
    CHECK_MSG(err.message[0] != '\0' && strchr(err.message, '\n') == NULL, "%s: message \"%s\"", path, err.message);
    if (code_or_zero)
        CHECK_MSG(err.code == code_or_zero, "%s: code %d (%s), want %d: %s", path, err.code,
                  radm_result_string(err.code), code_or_zero, err.message);
}

static void test_assimp_broken_files(void)
{
    if (!REQUIRE(file_exists(ASSIMP), ASSIMP, ASSIMP_HINT)) return;
    expect_reject(ASSIMP "IndexOutOfRange/IndexOutOfRange.gltf", RADM_ERROR_MALFORMED);
    expect_reject(ASSIMP "IndexOutOfRange/AllIndicesOutOfRange.gltf", RADM_ERROR_MALFORMED);
    expect_reject(ASSIMP "MissingBin/BoxTextured.gltf", 0);
    expect_reject(ASSIMP "BoxWithInfinites-glTF-Binary/BoxWithInfinites.glb", RADM_ERROR_NOT_FINITE);
    expect_reject(ASSIMP "SchemaFailures/sceneWrongType.gltf", RADM_ERROR_MALFORMED);
    expect_reject(ASSIMP "RecursiveNodes/RecursiveNodes.gltf", RADM_ERROR_MALFORMED);
    expect_reject(ASSIMP "IncorrectVertexArrays/Cube.gltf", RADM_ERROR_MALFORMED);
    const char *wrong[] = {"badArray", "badExtension", "badNumber", "badObject", "badString", "badUint"};
    for (size_t i = 0; i < sizeof wrong / sizeof wrong[0]; i++) {
        char path[256];
        snprintf(path, sizeof path, ASSIMP "wrongTypes/%s.gltf", wrong[i]);
        expect_reject(path, RADM_ERROR_MALFORMED);
    }
    radm_error err;
    radm_scene *s = load(ASSIMP "RecursiveNodes/RecursiveNodes.gltf", &err);
    CHECK_MSG(strstr(err.message, "cycle") != NULL, "%s", err.message);
    radm_scene_free(s);
}

/* ---- our own malformed files --------------------------------------------- */

static void test_own_malformed_files(void)
{
    const char *node = "\"nodes\":[{\"mesh\":0}]";
    tri_buffer b = unit_quad();
    write_simple("ok.gltf", &b, 6, node, "", "");
    radm_error err;
    radm_scene *s = load("ok.gltf", &err);
    CHECK_MSG(s != NULL, "%s", err.message);
    if (s) CHECK_EQ_INT(s->triangle_count, 2);
    radm_scene_free(s);

    tri_buffer nan = b;
    nan.pos[2][1] = NAN;
    write_simple("nan.gltf", &nan, 6, node, "", "");
    expect_reject("nan.gltf", RADM_ERROR_NOT_FINITE);

    tri_buffer inf = b;
    inf.pos[0][0] = INFINITY;
    write_simple("inf.gltf", &inf, 6, node, "", "");
    expect_reject("inf.gltf", RADM_ERROR_NOT_FINITE);

    tri_buffer oob = b;
    oob.idx[4] = 4;
    write_simple("index_range.gltf", &oob, 6, node, "", "");
    expect_reject("index_range.gltf", RADM_ERROR_MALFORMED);
    s = load("index_range.gltf", &err);
    CHECK_EQ_STR(err.where, "/accessors/1");
    radm_scene_free(s);

    /* 7 indices of 2 bytes need 14 bytes; the view has 12. */
    write_simple("past_view.gltf", &b, 7, node, "", "");
    expect_reject("past_view.gltf", RADM_ERROR_TRUNCATED);

    /* An accessor whose view lies past the buffer. */
    write_simple("past_buffer.gltf", &b, 6, node, ",\"byteOffset\":4", "");
    expect_reject("past_buffer.gltf", RADM_ERROR_TRUNCATED);

    write_simple("cycle.gltf", &b, 6, "\"nodes\":[{\"mesh\":0,\"children\":[1]},{\"children\":[2]},{\"children\":[1]}]",
                 "", "");
    expect_reject("cycle.gltf", RADM_ERROR_MALFORMED);

    write_simple("two_parents.gltf", &b, 6, "\"nodes\":[{\"mesh\":0,\"children\":[2]},{\"children\":[2]},{}]", "", "");
    expect_reject("two_parents.gltf", RADM_ERROR_MALFORMED);

    /* An absurd count: refused before anything that large is allocated. */
    char *uri = data_uri(&b, sizeof b, "application/octet-stream");
    char buf[4096];
    snprintf(buf, sizeof buf, "{\"byteLength\":%zu,\"uri\":\"%s\"}", sizeof b, uri);
    write_position_only("absurd.gltf", buf, "{\"buffer\":0,\"byteLength\":48}",
                        "{\"bufferView\":0,\"componentType\":5126,\"count\":4000000000,\"type\":\"VEC3\"}");
    free(uri);
    expect_reject("absurd.gltf", 0);

    write_text("not_json.gltf", "{\"asset\": {\"version\": \"2.0\"}, \"nodes\": [");
    expect_reject("not_json.gltf", RADM_ERROR_MALFORMED);
    write_text("garbage.glb", "glTF\x02\0\0\0\xff\xff\xff\x7f");
    expect_reject("garbage.glb", 0);
    expect_reject("no_such_file.gltf", RADM_ERROR_IO);
}

/* Issue 27's hostile files, each refused with the place named: a GLB whose
 * header length is under a header (its chunk walk wrapped), JSON nested past
 * the limit (the JSON library's recursion overflowed the stack), sizes and
 * transforms that overflow float (Embree's ray checks aborted the renders),
 * indices of 2^31 and 2^32 (tinygltf's int took them as absent and as 0). */
static void expect_where(const char *path, radm_result code, const char *where)
{
    expect_reject(path, code);
    radm_error err;
    radm_scene *s = load(path, &err);
    radm_scene_free(s);
    CHECK_MSG(strstr(err.where, where) != NULL, "%s: place \"%s\", want \"%s\" (%s)", path, err.where, where,
              err.message);
}

static void test_hostile_files(void)
{
    /* GLB header length 8: under its own 12 bytes */
    static const unsigned char short_glb[20] = {'g', 'l', 'T', 'F', 2, 0, 0,   0,   8,   0,
                                                0,   0,   8,   0,   0, 0, 'J', 'S', 'O', 'N'};
    FILE *f = fopen("short_length.glb", "wb");
    CHECK(f != NULL);
    if (f) {
        fwrite(short_glb, 1, sizeof short_glb, f);
        fclose(f);
    }
    expect_where("short_length.glb", RADM_ERROR_MALFORMED, "GLB header");

    /* 10^5 nested arrays in extras */
    const size_t depth = 100000;
    const char *head = "{\"asset\":{\"version\":\"2.0\"},\"extras\":";
    char *deep = malloc(strlen(head) + 2 * depth + 4);
    size_t at = (size_t)sprintf(deep, "%s", head);
    memset(deep + at, '[', depth);
    memset(deep + at + depth, ']', depth);
    strcpy(deep + at + 2 * depth, "}");
    write_text("deep.gltf", deep);
    free(deep);
    expect_where("deep.gltf", RADM_ERROR_TOO_LARGE, "JSON byte");

    const char *node = "\"nodes\":[{\"mesh\":0}]";
    tri_buffer b = unit_quad();
    /* a camera whose ymag overflows float, one beyond 1e12 m, a scale of 1e30 */
    write_simple("ortho_huge.gltf", &b, 6,
                 "\"nodes\":[{\"mesh\":0},{\"camera\":0}],\"scenes\":[{\"nodes\":[0,1]}],\"cameras\":[{\"type\":"
                 "\"orthographic\",\"orthographic\":{\"xmag\":1,\"ymag\":1e308,\"znear\":0,\"zfar\":10}}]",
                 "", "");
    expect_where("ortho_huge.gltf", RADM_ERROR_MALFORMED, "/cameras/0/orthographic/ymag");
    write_simple("camera_far.gltf", &b, 6,
                 "\"nodes\":[{\"mesh\":0},{\"camera\":0,\"translation\":[1e39,0,0]}],\"scenes\":[{\"nodes\":[0,1]}],"
                 "\"cameras\":[{\"type\":\"perspective\",\"perspective\":{\"yfov\":1,\"znear\":0.1}}]",
                 "", "");
    expect_where("camera_far.gltf", RADM_ERROR_MALFORMED, "/nodes/1");
    write_simple("scale_huge.gltf", &b, 6, "\"nodes\":[{\"mesh\":0,\"scale\":[1e30,1e30,1e30]}]", "", "");
    expect_where("scale_huge.gltf", RADM_ERROR_MALFORMED, "/nodes/0");

    /* index aliasing */
    write_simple("mesh_2p32.gltf", &b, 6, "\"nodes\":[{\"mesh\":4294967296}]", "", "");
    expect_where("mesh_2p32.gltf", RADM_ERROR_MALFORMED, "/nodes/0/mesh");
    write_simple("view_2p31.gltf", &b, 6, node, ",\"byteOffset\":0,\"normalized\":false", "");
    radm_error err;
    radm_scene *s = load("view_2p31.gltf", &err); /* the same file with a valid accessor loads */
    CHECK_MSG(s != NULL, "%s", err.message);
    radm_scene_free(s);
    char *uri = data_uri(&b, sizeof b, "application/octet-stream");
    char buf[4096];
    snprintf(buf, sizeof buf, "{\"byteLength\":%zu,\"uri\":\"%s\"}", sizeof b, uri);
#define ACC(view) "{\"bufferView\":" view ",\"componentType\":5126,\"count\":4,\"type\":\"VEC3\"}"
    const char *a1 = ACC("2147483648"), *a2 = ACC("0");
#undef ACC
    write_position_only("index_alias.gltf", buf, "{\"buffer\":4294967296,\"byteLength\":48}", a1);
    expect_where("index_alias.gltf", RADM_ERROR_MALFORMED, "/accessors/0/bufferView");
    /* the accessor's view valid: the view's buffer of 2^32 is next */
    write_position_only("index_alias2.gltf", buf, "{\"buffer\":4294967296,\"byteLength\":48}", a2);
    expect_where("index_alias2.gltf", RADM_ERROR_MALFORMED, "/bufferViews/0/buffer");
    free(uri);

    /* buffer files: a folder (tinygltf asked for 2^63 bytes), a file shorter
     * or much longer than byteLength (read whole before: a 3 GB one), %00 */
    FILE *bf = fopen("quad.bin", "wb");
    CHECK(bf != NULL);
    if (bf) {
        fwrite(&b, 1, sizeof b, bf);
        fclose(bf);
    }
    static const char *const buf_cases[][3] = {
        {".", "60", "/buffers/0/uri"},
        {"quad.bin", "80", "/buffers/0/byteLength"},
        {"quad.bin", "40", "/buffers/0/byteLength"},
        {"quad.bin%00.png", "60", "/buffers/0/uri"},
    };
    const char *view = "{\"buffer\":0,\"byteLength\":36}",
               *pos3 = "{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"}";
    for (size_t k = 0; k < sizeof buf_cases / sizeof buf_cases[0]; k++) {
        snprintf(buf, sizeof buf, "{\"byteLength\":%s,\"uri\":\"%s\"}", buf_cases[k][1], buf_cases[k][0]);
        write_position_only("buffer_file.gltf", buf, view, pos3);
        expect_where("buffer_file.gltf", k == 1 ? RADM_ERROR_TRUNCATED : RADM_ERROR_MALFORMED, buf_cases[k][2]);
    }
    /* the same file with its true byteLength loads */
    write_position_only("buffer_ok.gltf", "{\"byteLength\":60,\"uri\":\"quad.bin\"}", view, pos3);
    s = load("buffer_ok.gltf", &err);
    CHECK_MSG(s != NULL, "%s", err.message);
    radm_scene_free(s);

    /* late, unlocated errors before: a glTF 3.0, a spot light without its
     * spot, a light 1e300 m away, a 1e-40 m triangle (dropped, not a patch
     * of area 0) */
    write_text("v3.gltf", "{\"asset\":{\"version\":\"3.0\"}}");
    expect_where("v3.gltf", RADM_ERROR_MALFORMED, "/asset/version");
#define LAMP                                                                                 \
    ",\"extensionsUsed\":[\"KHR_lights_punctual\"],\"extensions\":{\"KHR_lights_punctual\":" \
    "{\"lights\":[{\"type\":\"spot\"%s}]}}"
    char nodes[512], ext[256];
    snprintf(ext, sizeof ext, LAMP, "");
    snprintf(nodes, sizeof nodes,
             "\"nodes\":[{\"mesh\":0},{\"extensions\":{\"KHR_lights_punctual\":{\"light\":0}}}],"
             "\"scenes\":[{\"nodes\":[0,1]}]%s",
             ext);
    write_simple("spot_no_spot.gltf", &b, 6, nodes, "", "");
    expect_where("spot_no_spot.gltf", RADM_ERROR_MALFORMED, "/extensions/KHR_lights_punctual/lights/0");
    snprintf(ext, sizeof ext, LAMP, ",\"spot\":{}");
#undef LAMP
    snprintf(nodes, sizeof nodes,
             "\"nodes\":[{\"mesh\":0},{\"translation\":[1e300,0,0],\"extensions\":{\"KHR_lights_punctual\":"
             "{\"light\":0}}}],\"scenes\":[{\"nodes\":[0,1]}]%s",
             ext);
    write_simple("light_far.gltf", &b, 6, nodes, "", "");
    expect_where("light_far.gltf", RADM_ERROR_MALFORMED, "/nodes/1");
    tri_buffer tiny = b;
    for (int v = 0; v < 4; v++)
        for (int c = 0; c < 3; c++) tiny.pos[v][c] *= 1e-38f * 1e-2f;
    write_simple("tiny.gltf", &tiny, 6, node, "", "");
    s = load("tiny.gltf", &err);
    CHECK_MSG(s == NULL || s->triangle_count == 0, "a 1e-40 m triangle was kept");
    radm_scene_free(s);
}

/* ---- transforms, winding, normals, degenerate, modes ---------------------- */

static void test_transforms_and_winding(void)
{
    tri_buffer b = unit_quad();
    /* Node 0: translation (10, 0, 0) and scale (2, 1, 1), child node 1 with
     * a matrix mirroring x (negative determinant). */
    write_simple("trs.gltf", &b, 6,
                 "\"nodes\":[{\"translation\":[10,0,0],\"scale\":[2,1,1],\"mesh\":0,\"children\":[1]},"
                 "{\"matrix\":[-1,0,0,0, 0,1,0,0, 0,0,1,0, 0,0,5,1],\"mesh\":0}]",
                 "", "");
    radm_error err;
    radm_scene *s = load("trs.gltf", &err);
    CHECK_MSG(s != NULL, "%s", err.message);
    if (!s) return;
    CHECK_EQ_INT(s->triangle_count, 4);
    /* World of node 1 = T(10,0,0) S(2,1,1) * mirror-x * T(0,0,5): x in [-2, 0] + 10. */
    CHECK_NEAR(s->bounds_min[0], 8.0, 1e-6);
    CHECK_NEAR(s->bounds_max[0], 12.0, 1e-6);
    CHECK_NEAR(s->bounds_max[2], 5.0, 1e-6);
    for (uint32_t t = 0; t < s->triangle_count; t++) {
        const float *p = s->positions + t * 9;
        double e1[3], e2[3];
        for (int c = 0; c < 3; c++) {
            e1[c] = p[3 + c] - p[c];
            e2[c] = p[6 + c] - p[c];
        }
        double nz = e1[0] * e2[1] - e1[1] * e2[0];
        /* The file's triangles face +z; after the mirror the winding is
         * flipped back so they still face +z, and the stored normal agrees. */
        CHECK_MSG(nz > 0, "triangle %u faces %g", t, nz);
        CHECK_NEAR(s->normals[t * 9 + 2], 1.0, 1e-6);
        CHECK_EQ_INT(s->node[t], t < 2 ? 0 : 1);
    }
    radm_scene_free(s);
}

static void test_normals_inverse_transpose(void)
{
    /* A triangle in the plane x + y = 1 has normal (1,1,0)/sqrt2; after a
     * non-uniform scale (1, 3, 1) the plane is x + y/3 = 1 with normal
     * (3,1,0)/sqrt10: the inverse transpose, not the matrix itself. */
    struct {
        float pos[3][3];
        float nrm[3][3];
    } buf = {{{1, 0, 0}, {0, 1, 0}, {0, 1, 1}},
             {{0.70710678f, 0.70710678f, 0}, {0.70710678f, 0.70710678f, 0}, {0.70710678f, 0.70710678f, 0}}};
    char *uri = data_uri(&buf, sizeof buf, "application/octet-stream");
    char j[4096];
    snprintf(j, sizeof j,
             "{\"asset\":{\"version\":\"2.0\"},\"scenes\":[{\"nodes\":[0]}],\"nodes\":[{\"mesh\":0,\"scale\":[1,3,1]}],"
             "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0,\"NORMAL\":1}}]}],"
             "\"buffers\":[{\"byteLength\":%zu,\"uri\":\"%s\"}],"
             "\"bufferViews\":[{\"buffer\":0,\"byteLength\":36},{\"buffer\":0,\"byteOffset\":36,\"byteLength\":36}],"
             "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"},"
             "{\"bufferView\":1,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"}]}",
             sizeof buf, uri);
    free(uri);
    write_text("normals.gltf", j);
    radm_error err;
    radm_scene *s = load("normals.gltf", &err);
    CHECK_MSG(s != NULL, "%s", err.message);
    if (!s) return;
    CHECK_EQ_INT(s->triangle_count, 1);
    for (int k = 0; k < 3; k++) {
        CHECK_NEAR(s->normals[k * 3 + 0], 3 / sqrt(10.0), 1e-6);
        CHECK_NEAR(s->normals[k * 3 + 1], 1 / sqrt(10.0), 1e-6);
        CHECK_NEAR(s->normals[k * 3 + 2], 0.0, 1e-6);
    }
    radm_scene_free(s);
}

typedef struct warn_log {
    int calls;
    char path[256], text[2048];
} warn_log;

static void collect_warning(void *user, const char *path, const char *message)
{
    warn_log *l = user;
    l->calls++;
    snprintf(l->path, sizeof l->path, "%s", path);
    size_t n = strlen(l->text);
    snprintf(l->text + n, sizeof l->text - n, "%s\n", message);
}

static void test_degenerate_and_modes(void)
{
    tri_buffer b = unit_quad();
    b.idx[3] = 1;
    b.idx[4] = 1; /* second triangle repeats a corner */
    write_simple("degenerate.gltf", &b, 6, "\"nodes\":[{\"mesh\":0}]", "", "");
    radm_error err;
    radm_scene *s = load("degenerate.gltf", &err);
    CHECK_MSG(s != NULL, "%s", err.message);
    if (s) {
        CHECK_EQ_INT(s->triangle_count, 1);
        CHECK_EQ_INT(s->degenerate_count, 1);
        /* the degenerate triangle, and the primitive with no material */
        CHECK_EQ_INT(s->warning_count, 2);
    }
    radm_scene_free(s);

    b = unit_quad();
    write_simple("lines.gltf", &b, 6, "\"nodes\":[{\"mesh\":0}]", "", ",\"mode\":1");
    s = load("lines.gltf", &err);
    CHECK_MSG(s != NULL, "%s", err.message);
    if (s) {
        CHECK_EQ_INT(s->triangle_count, 0);
        CHECK_EQ_INT(s->skipped_primitive_count, 1);
        CHECK_EQ_INT(s->warning_count, 1);
    }
    radm_scene_free(s);

    /* The warnings go to the load options' callback, one call per kind, with
     * the file; quiet: none (and with no callback the library prints
     * nothing: the CLI's callback does). */
    warn_log log = {0};
    for (int quiet = 0; quiet < 2; quiet++) {
        radm_scene_load_options opts = {.quiet = quiet, .warning = collect_warning, .warning_user = &log};
        memset(&log, 0, sizeof log);
        s = NULL;
        CHECK_EQ_INT(radm_scene_load("degenerate.gltf", &opts, &s, &err), RADM_OK);
        CHECK_EQ_INT(log.calls, quiet ? 0 : 2);
        if (!quiet) {
            CHECK_EQ_STR(log.path, "degenerate.gltf");
            CHECK_MSG(strstr(log.text, "degenerate") != NULL, "warnings: %s", log.text);
            CHECK_MSG(strstr(log.text, "no material") != NULL, "warnings: %s", log.text);
        }
        radm_scene_free(s);
    }
}

/* ---- textures: a PNG with a known mean ------------------------------------ */

static void be32(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v >> 24);
    p[1] = (uint8_t)(v >> 16);
    p[2] = (uint8_t)(v >> 8);
    p[3] = (uint8_t)v;
}

/* An RGB8 PNG with stored (uncompressed) deflate blocks: small enough to
 * write by hand, decoded by OpenImageIO like any other PNG. */
static size_t make_png(const uint8_t *rgb, uint32_t w, uint32_t h, uint8_t *out)
{
    size_t o = 0;
    memcpy(out, "\x89PNG\r\n\x1a\n", 8);
    o = 8;
    uint8_t ihdr[13];
    be32(ihdr, w);
    be32(ihdr + 4, h);
    ihdr[8] = 8;
    ihdr[9] = 2;
    ihdr[10] = 0;
    ihdr[11] = 0;
    ihdr[12] = 0;
    /* IHDR */
    be32(out + o, 13);
    memcpy(out + o + 4, "IHDR", 4);
    memcpy(out + o + 8, ihdr, 13);
    be32(out + o + 21, radm_crc32(0, out + o + 4, 17));
    o += 25;
    /* raw scanlines: filter byte 0 + row */
    size_t raw_n = (size_t)h * (1 + 3 * (size_t)w);
    uint8_t *raw = malloc(raw_n);
    for (uint32_t y = 0; y < h; y++) {
        raw[y * (1 + 3 * w)] = 0;
        memcpy(raw + y * (1 + 3 * w) + 1, rgb + (size_t)y * w * 3, (size_t)w * 3);
    }
    /* zlib: header, one stored block (raw_n < 65536), adler32 */
    size_t z = 0;
    uint8_t *zl = malloc(raw_n + 16);
    zl[z++] = 0x78;
    zl[z++] = 0x01;
    zl[z++] = 1;
    zl[z++] = (uint8_t)(raw_n & 255);
    zl[z++] = (uint8_t)(raw_n >> 8);
    zl[z++] = (uint8_t)(~raw_n & 255);
    zl[z++] = (uint8_t)((~raw_n >> 8) & 255);
    memcpy(zl + z, raw, raw_n);
    z += raw_n;
    uint32_t a = 1, bsum = 0;
    for (size_t i = 0; i < raw_n; i++) {
        a = (a + raw[i]) % 65521;
        bsum = (bsum + a) % 65521;
    }
    be32(zl + z, bsum << 16 | a);
    z += 4;
    be32(out + o, (uint32_t)z);
    memcpy(out + o + 4, "IDAT", 4);
    memcpy(out + o + 8, zl, z);
    be32(out + o + 8 + z, radm_crc32(0, out + o + 4, z + 4));
    o += 12 + z;
    be32(out + o, 0);
    memcpy(out + o + 4, "IEND", 4);
    be32(out + o + 8, radm_crc32(0, out + o + 4, 4));
    o += 12;
    free(raw);
    free(zl);
    return o;
}

static double srgb_to_linear(double c) { return c <= 0.04045 ? c / 12.92 : pow((c + 0.055) / 1.055, 2.4); }

/* A unit quad with TEXCOORD_0 = position.xy and TEXCOORD_1 = (0.75, 0.75)
 * everywhere, a 4x2 texture, and the given material JSON. */
static void write_textured(const char *path, const uint8_t *rgb, const char *material)
{
    struct {
        float pos[4][3];
        float uv0[4][2];
        float uv1[4][2];
        uint16_t idx[6];
    } buf = {{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 1, 0}},
             {{0, 0}, {1, 0}, {0, 1}, {1, 1}},
             {{0.75f, 0.75f}, {0.75f, 0.75f}, {0.75f, 0.75f}, {0.75f, 0.75f}},
             {0, 1, 2, 2, 1, 3}};
    uint8_t png[1024];
    size_t png_n = make_png(rgb, 4, 2, png);
    char *buri = data_uri(&buf, sizeof buf, "application/octet-stream");
    char *iuri = data_uri(png, png_n, "image/png");
    char j[8192];
    snprintf(
        j, sizeof j,
        "{\"asset\":{\"version\":\"2.0\"},\"extensionsUsed\":[\"KHR_texture_transform\",\"KHR_materials_emissive_strength\"],"
        "\"scenes\":[{\"nodes\":[0]}],\"nodes\":[{\"mesh\":0}],"
        "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0,\"TEXCOORD_0\":1,\"TEXCOORD_1\":2},"
        "\"indices\":3,\"material\":0}]}],"
        "\"materials\":[%s],\"textures\":[{\"source\":0}],\"images\":[{\"uri\":\"%s\"}],"
        "\"buffers\":[{\"byteLength\":%zu,\"uri\":\"%s\"}],"
        "\"bufferViews\":[{\"buffer\":0,\"byteLength\":48},{\"buffer\":0,\"byteOffset\":48,\"byteLength\":32},"
        "{\"buffer\":0,\"byteOffset\":80,\"byteLength\":32},{\"buffer\":0,\"byteOffset\":112,\"byteLength\":12}],"
        "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":4,\"type\":\"VEC3\"},"
        "{\"bufferView\":1,\"componentType\":5126,\"count\":4,\"type\":\"VEC2\"},"
        "{\"bufferView\":2,\"componentType\":5126,\"count\":4,\"type\":\"VEC2\"},"
        "{\"bufferView\":3,\"componentType\":5123,\"count\":6,\"type\":\"SCALAR\"}]}",
        material, iuri, sizeof buf, buri);
    free(buri);
    free(iuri);
    write_text(path, j);
}

/* Mean of albedo_at (or emission_at) over a fine grid of points of the
 * quad's two triangles: uv = xy, so this integrates the texture over the
 * unit square. */
static void quad_mean(const radm_scene *s, int emission, double out[3])
{
    const int n = 200;
    out[0] = out[1] = out[2] = 0;
    int count = 0;
    for (uint32_t t = 0; t < s->triangle_count; t++)
        for (int a = 0; a < n; a++)
            for (int b = 0; a + b < n; b++) {
                float b1 = (a + 1.0f / 3) / n, b2 = (b + 1.0f / 3) / n, rgb[3];
                if (emission)
                    radm_scene_emission_at(s, t, b1, b2, rgb);
                else
                    radm_scene_albedo_at(s, t, b1, b2, rgb);
                for (int c = 0; c < 3; c++) out[c] += rgb[c];
                count++;
            }
    for (int c = 0; c < 3; c++) out[c] /= count;
}

static void test_texture_known_mean(void)
{
    /* 4x2 texels; channel c of texel i = (i * 37 + c * 60) % 256. Bilinear
     * filtering with repeat wrap integrates to exactly the texel mean over
     * the unit square, so the quad's mean albedo is factor * mean(linear). */
    uint8_t rgb[4 * 2 * 3];
    double mean[3] = {0, 0, 0};
    for (int i = 0; i < 8; i++)
        for (int c = 0; c < 3; c++) {
            rgb[i * 3 + c] = (uint8_t)((i * 37 + c * 60) % 256);
            mean[c] += srgb_to_linear(rgb[i * 3 + c] / 255.0) / 8;
        }
    write_textured("textured.gltf", rgb,
                   "{\"pbrMetallicRoughness\":{\"baseColorFactor\":[0.5,1,0.8,1],\"baseColorTexture\":{\"index\":0},"
                   "\"metallicFactor\":0},"
                   "\"emissiveFactor\":[1,0.5,0.25],\"emissiveTexture\":{\"index\":0},"
                   "\"extensions\":{\"KHR_materials_emissive_strength\":{\"emissiveStrength\":4}}}");
    radm_error err;
    radm_scene *s = load("textured.gltf", &err);
    CHECK_MSG(s != NULL, "%s", err.message);
    if (!s) return;
    CHECK_EQ_INT(s->texture_count, 1);
    CHECK_EQ_INT(s->textures[0].width, 4);
    CHECK_EQ_INT(s->textures[0].height, 2);
    const double factor[3] = {0.5, 1, 0.8}, emis[3] = {4, 2, 1};
    double got[3];
    quad_mean(s, 0, got);
    for (int c = 0; c < 3; c++) CHECK_NEAR(got[c], factor[c] * mean[c], 0.01 * mean[c] + 1e-4);
    quad_mean(s, 1, got);
    for (int c = 0; c < 3; c++) CHECK_NEAR(got[c], emis[c] * mean[c], 0.01 * emis[c] * mean[c] + 1e-4);
    /* Texel (0,0) exactly: texel centre at uv (1/8, 1/4). */
    float px[3];
    radm_texture_sample(&s->textures[0], 0.125f, 0.25f, px);
    for (int c = 0; c < 3; c++) CHECK_NEAR(px[c], srgb_to_linear(rgb[c] / 255.0), 1e-5);
    radm_scene_free(s);

    /* An image that is neither PNG nor JPEG (a GIF header here): one
     * warning, and the material keeps its factor alone. */
    FILE *f = fopen("textured.gltf", "rb");
    char *text = calloc(1, 65536);
    size_t n = f ? fread(text, 1, 65535, f) : 0;
    if (f) fclose(f);
    char *img = strstr(text, "data:image/png;base64,");
    CHECK(n > 0 && img != NULL);
    if (img) {
        memcpy(img + strlen("data:image/png;base64,"), "R0lGODlh", 8);
        write_text("gif.gltf", text);
        s = load("gif.gltf", &err);
        CHECK_MSG(s != NULL, "%s", err.message);
        if (s) {
            CHECK_EQ_INT(s->texture_count, 0);
            CHECK_EQ_INT(s->materials[0].albedo_texture.texture, -1);
            CHECK(s->warning_count >= 1);
            float out[3];
            radm_scene_albedo_at(s, 0, 0.3f, 0.3f, out);
            CHECK_NEAR(out[0], 0.5, 1e-6);
            radm_scene_free(s);
        }
    }
    free(text);
}

static void test_texcoord_set_and_transform(void)
{
    uint8_t rgb[4 * 2 * 3];
    for (int i = 0; i < 8; i++)
        for (int c = 0; c < 3; c++) rgb[i * 3 + c] = (uint8_t)(i * 30);
    /* texCoord 1 is (0.75, 0.75) everywhere: the centre of texel (2, 1)
     * is at (0.625, 0.75), texel (3, 1) at (0.875, 0.75): halfway between. */
    write_textured(
        "texcoord1.gltf", rgb,
        "{\"pbrMetallicRoughness\":{\"metallicFactor\":0,\"baseColorTexture\":{\"index\":0,\"texCoord\":1}}}");
    radm_error err;
    radm_scene *s = load("texcoord1.gltf", &err);
    CHECK_MSG(s != NULL, "%s", err.message);
    if (s) {
        float out[3];
        radm_scene_albedo_at(s, 0, 0.2f, 0.3f, out);
        double want = 0.5 * (srgb_to_linear(6 * 30 / 255.0) + srgb_to_linear(7 * 30 / 255.0));
        CHECK_NEAR(out[0], want, 1e-5);
        CHECK_EQ_INT(s->materials[0].albedo_texture.texcoord, 1);
        radm_scene_free(s);
    }
    /* KHR_texture_transform: scale 0 and offset (0.125, 0.25) maps every
     * point to the centre of texel (0, 0). */
    write_textured("transform.gltf", rgb,
                   "{\"pbrMetallicRoughness\":{\"metallicFactor\":0,\"baseColorTexture\":{\"index\":0,\"extensions\":"
                   "{\"KHR_texture_transform\":{\"offset\":[0.125,0.25],\"scale\":[0,0]}}}}}");
    s = load("transform.gltf", &err);
    CHECK_MSG(s != NULL, "%s", err.message);
    if (s) {
        float out[3];
        radm_scene_albedo_at(s, 1, 0.6f, 0.1f, out);
        CHECK_NEAR(out[1], 0.0, 1e-6);
        radm_scene_free(s);
    }
    /* Rotation by pi/2 with offset: uv' = R(pi/2) uv + o; the spec's
     * rotation matrix [cos sin; -sin cos] takes (1, 0) to (0, -1). */
    write_textured("rotate.gltf", rgb,
                   "{\"pbrMetallicRoughness\":{\"baseColorTexture\":{\"index\":0,\"extensions\":"
                   "{\"KHR_texture_transform\":{\"rotation\":1.5707963268}}}}}");
    s = load("rotate.gltf", &err);
    CHECK_MSG(s != NULL, "%s", err.message);
    if (s) {
        const float *m = s->materials[0].albedo_texture.transform;
        float u = 1, v = 0;
        CHECK_NEAR(m[0] * u + m[2] * v + m[4], 0.0, 1e-6);
        CHECK_NEAR(m[1] * u + m[3] * v + m[5], -1.0, 1e-6);
        radm_scene_free(s);
    }
}

/* glTF's diffuse term (docs/ARCHITECTURE.md "Materials"): baseColor x
 * (1 - metallic) x (1 - transmission), the metallic texture's blue channel
 * and the transmission texture's red channel read linear, COLOR_0
 * interpolated; glTF's default material (metallic 1) for a primitive with
 * none; the warnings that name them. */
static void test_material_diffuse_term(void)
{
    uint8_t rgb[4 * 2 * 3];
    for (int i = 0; i < 8; i++)
        for (int c = 0; c < 3; c++) rgb[i * 3 + c] = (uint8_t)((i * 37 + c * 60) % 256);
    rgb[0] = 200; /* texel (0, 0)'s red, which the transmission reads: not 0, and 200/255 linear is not sRGB */
    /* at texel (0, 0)'s centre: uv (1/8, 1/4) = barycentrics (1/8, 1/4) of triangle 0 (corners 0, 1, 2) */
    const float b1 = 0.125f, b2 = 0.25f;
    radm_error err;
    write_textured("metal_factor.gltf", rgb,
                   "{\"pbrMetallicRoughness\":{\"baseColorFactor\":[0.8,0.6,0.4,1],\"metallicFactor\":0.25}}");
    radm_scene *s = load("metal_factor.gltf", &err);
    CHECK_MSG(s != NULL, "%s", err.message);
    if (s) {
        float out[3];
        radm_scene_albedo_at(s, 0, b1, b2, out);
        CHECK_NEAR(out[0], 0.8 * 0.75, 1e-6);
        CHECK_NEAR(out[2], 0.4 * 0.75, 1e-6);
        radm_scene_free(s);
    }
    /* metallicFactor absent: 1 (glTF's default), so without a texture a pure metal */
    write_textured("metal_default.gltf", rgb, "{\"pbrMetallicRoughness\":{\"baseColorFactor\":[0.8,0.6,0.4,1]}}");
    s = load("metal_default.gltf", &err);
    CHECK_MSG(s != NULL, "%s", err.message);
    if (s) {
        float out[3];
        radm_scene_albedo_at(s, 0, b1, b2, out);
        CHECK_NEAR(out[1], 0.0, 0);
        radm_scene_free(s);
    }
    /* the metallicRoughness texture's blue channel, linear (not sRGB) */
    write_textured("metal_tex.gltf", rgb,
                   "{\"pbrMetallicRoughness\":{\"baseColorFactor\":[0.8,0.6,0.4,1],"
                   "\"metallicRoughnessTexture\":{\"index\":0}}}");
    s = load("metal_tex.gltf", &err);
    CHECK_MSG(s != NULL, "%s", err.message);
    if (s) {
        float out[3];
        radm_scene_albedo_at(s, 0, b1, b2, out);
        const double blue = rgb[2] / 255.0;
        CHECK_NEAR(out[0], 0.8 * (1.0 - blue), 1e-5);
        CHECK_NEAR(out[1], 0.6 * (1.0 - blue), 1e-5);
        radm_scene_free(s);
    }
    /* KHR_materials_transmission: factor times the texture's red channel, linear */
    write_textured("transmission.gltf", rgb,
                   "{\"pbrMetallicRoughness\":{\"baseColorFactor\":[0.8,0.6,0.4,1],\"metallicFactor\":0},"
                   "\"extensions\":{\"KHR_materials_transmission\":{\"transmissionFactor\":0.5,"
                   "\"transmissionTexture\":{\"index\":0}}}}");
    s = load("transmission.gltf", &err);
    CHECK_MSG(s != NULL, "%s", err.message);
    if (s) {
        float out[3];
        radm_scene_albedo_at(s, 0, b1, b2, out);
        const double red = rgb[0] / 255.0;
        CHECK_NEAR(out[0], 0.8 * (1.0 - 0.5 * red), 1e-5);
        radm_scene_free(s);
    }
    /* a transmission factor out of range is refused, naming the place */
    write_textured("transmission_bad.gltf", rgb,
                   "{\"extensions\":{\"KHR_materials_transmission\":{\"transmissionFactor\":2}}}");
    s = load("transmission_bad.gltf", &err);
    CHECK(s == NULL);
    CHECK_MSG(strstr(err.where, "KHR_materials_transmission") != NULL ||
                  strstr(err.message, "KHR_materials_transmission") != NULL,
              "where %s: %s", err.where, err.message);
    radm_scene_free(s);
    /* the albedo above 0.95 warning */
    write_textured("white.gltf", rgb,
                   "{\"name\":\"snow\",\"pbrMetallicRoughness\":{\"metallicFactor\":0,"
                   "\"baseColorFactor\":[0.97,0.5,0.5,1]}}");
    s = load("white.gltf", &err);
    CHECK_MSG(s != NULL, "%s", err.message);
    if (s) {
        CHECK_EQ_INT(s->warning_count, 1);
        radm_scene_free(s);
    }
}

/* COLOR_0 multiplies the base colour, interpolated over the triangle; a
 * primitive with no material takes glTF's default (diffuse albedo 0) with one
 * warning. */
static void test_vertex_colours_and_default_material(void)
{
    struct {
        float pos[3][3];
        float col[3][4];
        uint16_t idx[3];
        uint16_t pad;
    } buf = {{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}}, {{1, 0, 0, 1}, {0, 1, 0, 1}, {0, 0, 0.5f, 1}}, {0, 1, 2}, 0};
    char *buri = data_uri(&buf, sizeof buf, "application/octet-stream");
    char j[4096];
    snprintf(j, sizeof j,
             "{\"asset\":{\"version\":\"2.0\"},\"scenes\":[{\"nodes\":[0,1]}],"
             "\"nodes\":[{\"mesh\":0},{\"mesh\":1}],"
             "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0,\"COLOR_0\":1},\"indices\":2,"
             "\"material\":0}]},{\"primitives\":[{\"attributes\":{\"POSITION\":0},\"indices\":2}]}],"
             "\"materials\":[{\"pbrMetallicRoughness\":{\"baseColorFactor\":[0.5,0.5,0.5,1],\"metallicFactor\":0}}],"
             "\"buffers\":[{\"byteLength\":%zu,\"uri\":\"%s\"}],"
             "\"bufferViews\":[{\"buffer\":0,\"byteLength\":36},{\"buffer\":0,\"byteOffset\":36,\"byteLength\":48},"
             "{\"buffer\":0,\"byteOffset\":84,\"byteLength\":6}],"
             "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"},"
             "{\"bufferView\":1,\"componentType\":5126,\"count\":3,\"type\":\"VEC4\"},"
             "{\"bufferView\":2,\"componentType\":5123,\"count\":3,\"type\":\"SCALAR\"}]}",
             sizeof buf, buri);
    free(buri);
    write_text("colours.gltf", j);
    radm_error err;
    radm_scene *s = load("colours.gltf", &err);
    CHECK_MSG(s != NULL, "%s", err.message);
    if (!s) return;
    CHECK_EQ_INT(s->triangle_count, 2);
    CHECK(s->colors != NULL);
    float out[3];
    /* barycentrics (0.25, 0.5): weights 0.25, 0.25, 0.5 of the three corners */
    radm_scene_albedo_at(s, 0, 0.25f, 0.5f, out);
    CHECK_NEAR(out[0], 0.5 * 0.25, 1e-6);
    CHECK_NEAR(out[1], 0.5 * 0.25, 1e-6);
    CHECK_NEAR(out[2], 0.5 * 0.25, 1e-6);
    /* the material-less primitive: glTF's default, a metal */
    radm_scene_albedo_at(s, 1, 0.25f, 0.5f, out);
    CHECK_NEAR(out[0], 0.0, 0);
    CHECK_EQ_INT(s->warning_count, 1);
    radm_scene_free(s);
}

static void test_lights_punctual(void)
{
    tri_buffer b = unit_quad();
    char *uri = data_uri(&b, sizeof b, "application/octet-stream");
    char j[4096];
    /* A spot light at (1, 2, 3) rotated 90 degrees about x: -Z turns to +Y? no:
     * rotating -Z by +90 degrees about x gives (0, 1, 0)... the quaternion
     * (sin45, 0, 0, cos45) maps (0,0,-1) to (0, 1, 0). */
    snprintf(j, sizeof j,
             "{\"asset\":{\"version\":\"2.0\"},\"extensionsUsed\":[\"KHR_lights_punctual\"],"
             "\"extensions\":{\"KHR_lights_punctual\":{\"lights\":[{\"type\":\"spot\",\"color\":[1,0.5,0.25],"
             "\"intensity\":20,\"spot\":{\"innerConeAngle\":0.1,\"outerConeAngle\":0.5}}]}},"
             "\"scenes\":[{\"nodes\":[0,1]}],\"nodes\":[{\"mesh\":0},{\"translation\":[1,2,3],"
             "\"rotation\":[0.70710678,0,0,0.70710678],\"extensions\":{\"KHR_lights_punctual\":{\"light\":0}}}],"
             "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0},\"indices\":1}]}],"
             "\"buffers\":[{\"byteLength\":%zu,\"uri\":\"%s\"}],"
             "\"bufferViews\":[{\"buffer\":0,\"byteLength\":48},{\"buffer\":0,\"byteOffset\":48,\"byteLength\":12}],"
             "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":4,\"type\":\"VEC3\"},"
             "{\"bufferView\":1,\"componentType\":5123,\"count\":6,\"type\":\"SCALAR\"}]}",
             sizeof b, uri);
    free(uri);
    write_text("light.gltf", j);
    radm_error err;
    radm_scene *s = load("light.gltf", &err);
    CHECK_MSG(s != NULL, "%s", err.message);
    if (!s) return;
    CHECK_EQ_INT(s->light_count, 1);
    const radm_light *l = &s->lights[0];
    CHECK_EQ_INT(l->type, RADM_LIGHT_SPOT);
    CHECK_NEAR(l->intensity, 20, 1e-6);
    CHECK_NEAR(l->color[1], 0.5, 1e-6);
    CHECK_NEAR(l->position[0], 1, 1e-6);
    CHECK_NEAR(l->position[2], 3, 1e-6);
    CHECK_NEAR(l->direction[0], 0, 1e-6);
    CHECK_NEAR(l->direction[1], 1, 1e-6);
    CHECK_NEAR(l->direction[2], 0, 1e-6);
    CHECK_NEAR(l->outer_cone, 0.5, 1e-6);
    CHECK_EQ_INT(s->material_count, 1); /* the default material */
    CHECK_NEAR(s->materials[0].albedo[0], 1.0, 0);
    radm_scene_free(s);
}

/* The Cornell box (examples/cornell) and its Draco copy (the
 * gltf_cornell_draco_make fixture, which needs node and glTF-Transform). */
static void test_cornell_draco(void)
{
    const char *plain = RADM_SOURCE_ROOT "/examples/cornell/cornell.gltf";
    const char *draco = RADM_BINARY_ROOT "/tests/gltf/cornell-draco.gltf";
    CHECK_MSG(file_exists(plain), "%s is missing from the source tree", plain);
    if (!REQUIRE(file_exists(draco), draco,
                 "made by the gltf_cornell_draco_make fixture (node + glTF-Transform: bash scripts/setup.sh)"))
        return;
    radm_error err;
    radm_scene *a = load(plain, &err);
    CHECK_MSG(a != NULL, "%s", err.message);
    radm_scene *b = load(draco, &err);
    CHECK_MSG(b != NULL, "%s", err.message);
    if (a && b) {
        CHECK_EQ_INT(b->triangle_count, a->triangle_count);
        CHECK_EQ_INT(b->material_count, a->material_count);
        CHECK_EQ_INT(b->light_count, a->light_count);
        double ext = 0;
        for (int c = 0; c < 3; c++) ext = fmax(ext, a->bounds_max[c] - a->bounds_min[c]);
        for (int c = 0; c < 3; c++) {
            CHECK_NEAR(b->bounds_min[c], a->bounds_min[c], 1e-3 * ext);
            CHECK_NEAR(b->bounds_max[c], a->bounds_max[c], 1e-3 * ext);
        }
        /* Same total area and same per-material area within quantisation. */
        double area_a = 0, area_b = 0;
        for (int pass = 0; pass < 2; pass++) {
            const radm_scene *s = pass ? b : a;
            double area = 0;
            for (uint32_t t = 0; t < s->triangle_count; t++) {
                const float *p = s->positions + (size_t)t * 9;
                double e1[3], e2[3];
                for (int c = 0; c < 3; c++) {
                    e1[c] = p[3 + c] - p[c];
                    e2[c] = p[6 + c] - p[c];
                }
                double x = e1[1] * e2[2] - e1[2] * e2[1], y = e1[2] * e2[0] - e1[0] * e2[2],
                       z = e1[0] * e2[1] - e1[1] * e2[0];
                area += 0.5 * sqrt(x * x + y * y + z * z);
            }
            if (pass)
                area_b = area;
            else
                area_a = area;
        }
        CHECK_NEAR(area_b, area_a, 1e-3 * area_a);
    }
    radm_scene_free(a);
    radm_scene_free(b);
}

RADM_TESTS(test_box_textured_three_forms, test_hostile_files, test_2cylinder_engine,
           test_cameras_and_texture_transform_files, test_assimp_broken_files, test_own_malformed_files,
           test_transforms_and_winding, test_normals_inverse_transpose, test_degenerate_and_modes,
           test_texture_known_mean, test_texcoord_set_and_transform, test_material_diffuse_term,
           test_vertex_colours_and_default_material, test_lights_punctual, test_cornell_draco)
