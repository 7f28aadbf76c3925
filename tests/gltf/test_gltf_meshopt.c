/* EXT_meshopt_compression and KHR_mesh_quantization, as the importer reads
 * them. The same scene must come out of a file whatever the pipeline did
 * to it before the bake: exactly when the compression is lossless, within
 * the quantization step (from the bit count and the extent) when it is not.
 * Files from glTF-Transform (the gltf_meshopt_make fixture) and files made
 * here with libmeshoptimizer's encoder (every mode and filter, KHR's name
 * too); KHR_mesh_quantization's every componentType with known values; and
 * the hostile files (one-line refusals with the JSON pointer, written to
 * meshopt-bad/ for the CLI tests). */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

#include <meshoptimizer.h>

#include "check.h"
#include "meshopt_decode.h"
#include "import_helpers.h"
#include "radm_gltf_import.h"

#define TOOLS      RADM_BINARY_ROOT "/tests/gltf/meshopt-tools/"
#define TOOLS_HINT "made by the gltf_meshopt_make fixture (node + glTF-Transform: bash scripts/setup.sh)"

/* ---- comparing two imports ----------------------------------------------- */

typedef struct tolerance {
    double pos, nrm, uv; /* per coordinate; 0: bit for bit */
} tolerance;

static double corner_distance(const float *a, const float *b, int n)
{
    double d = 0;
    for (int c = 0; c < n; c++) d = fmax(d, fabs((double)a[c] - b[c]));
    return d;
}

/* Triangle tb of b against ta of a with its corners rotated by r (the index
 * codec may rotate a triangle; the winding stays). */
static double triangle_distance(const radm_scene *a, uint32_t ta, const radm_scene *b, uint32_t tb, int r)
{
    double d = 0;
    for (int k = 0; k < 3; k++)
        d = fmax(d, corner_distance(a->positions + (size_t)ta * 9 + (size_t)((k + r) % 3) * 3,
                                    b->positions + (size_t)tb * 9 + (size_t)k * 3, 3));
    return d;
}

/* Corner c's texture coordinates as the albedo texture is sampled: through
 * its material's KHR_texture_transform (gltfpack dequantizes them there). */
static void sampled_uv(const radm_scene *s, size_t c, float out[2])
{
    const float *m = s->materials[s->material[c / 3]].albedo_texture.transform, *q = s->uv[0] + c * 2;
    out[0] = m[0] * q[0] + m[2] * q[1] + m[4];
    out[1] = m[1] * q[0] + m[3] * q[1] + m[5];
}

/* The largest range of a sampled texture coordinate over the scene. */
static double uv_extent(const radm_scene *s)
{
    double lo[2] = {INFINITY, INFINITY}, hi[2] = {-INFINITY, -INFINITY}, e = 0;
    for (size_t c = 0; s->uv[0] && c < (size_t)s->triangle_count * 3; c++) {
        float q[2];
        sampled_uv(s, c, q);
        for (int k = 0; k < 2; k++) lo[k] = fmin(lo[k], q[k]), hi[k] = fmax(hi[k], q[k]);
    }
    for (int k = 0; k < 2; k++) e = fmax(e, hi[k] - lo[k]);
    return e;
}

/* Same triangles (in any order, each triangle's corners in any rotation),
 * each on the same material, normals and texture coordinates within tol;
 * same materials and textures. Returns the largest position difference. */
static double compare_scenes(const char *what, const radm_scene *a, const radm_scene *b, tolerance tol)
{
    CHECK_MSG(a->triangle_count == b->triangle_count, "%s: %u triangles, the original %u", what, b->triangle_count,
              a->triangle_count);
    CHECK_MSG(a->material_count == b->material_count, "%s: %u materials, the original %u", what, b->material_count,
              a->material_count);
    if (a->triangle_count != b->triangle_count || a->material_count != b->material_count) return INFINITY;
    for (uint32_t m = 0; m < a->material_count; m++) {
        const radm_material *x = &a->materials[m], *y = &b->materials[m];
        CHECK_EQ_STR(x->name, y->name);
        for (int c = 0; c < 3; c++) {
            CHECK_MSG(x->albedo[c] == y->albedo[c] && x->emission[c] == y->emission[c], "%s: material %u differs", what,
                      m);
        }
        CHECK_MSG(x->metallic == y->metallic && (x->albedo_texture.texture < 0) == (y->albedo_texture.texture < 0),
                  "%s: material %u differs", what, m);
    }
    CHECK_EQ_INT(b->texture_count, a->texture_count);
    for (uint32_t t = 0; t < a->texture_count && t < b->texture_count; t++) {
        const radm_texture *x = &a->textures[t], *y = &b->textures[t];
        CHECK_MSG(x->width == y->width && x->height == y->height &&
                      memcmp(x->rgb, y->rgb, (size_t)x->width * x->height * 3 * sizeof(float)) == 0,
                  "%s: texture %u differs", what, t);
    }
    CHECK_MSG((a->uv[0] == NULL) == (b->uv[0] == NULL), "%s: texture coordinates present in one only", what);
    char *used = calloc(a->triangle_count + 1, 1);
    double worst = 0, worst_n = 0, worst_uv = 0;
    for (uint32_t tb = 0; tb < b->triangle_count; tb++) {
        uint32_t best = UINT32_MAX;
        int best_r = 0;
        double best_d = INFINITY;
        for (uint32_t ta = 0; ta < a->triangle_count; ta++) {
            if (used[ta] || a->material[ta] != b->material[tb]) continue;
            for (int r = 0; r < 3; r++) {
                double d = triangle_distance(a, ta, b, tb, r);
                if (d < best_d) best_d = d, best = ta, best_r = r;
            }
        }
        if (best == UINT32_MAX) {
            CHECK_MSG(0, "%s: triangle %u has no counterpart", what, tb);
            break;
        }
        used[best] = 1;
        worst = fmax(worst, best_d);
        for (int k = 0; k < 3; k++) {
            const size_t ca = (size_t)best * 3 + (size_t)((k + best_r) % 3), cb = (size_t)tb * 3 + (size_t)k;
            worst_n = fmax(worst_n, corner_distance(a->normals + ca * 3, b->normals + cb * 3, 3));
            if (a->uv[0] && b->uv[0]) {
                float ua[2], ub[2];
                sampled_uv(a, ca, ua);
                sampled_uv(b, cb, ub);
                worst_uv = fmax(worst_uv, corner_distance(ua, ub, 2));
            }
        }
    }
    free(used);
    CHECK_MSG(worst <= tol.pos, "%s: a position moved by %.3g, more than %.3g", what, worst, tol.pos);
    CHECK_MSG(worst_n <= tol.nrm, "%s: a normal moved by %.3g, more than %.3g", what, worst_n, tol.nrm);
    CHECK_MSG(worst_uv <= tol.uv, "%s: a texture coordinate moved by %.3g, more than %.3g", what, worst_uv, tol.uv);
    printf("%s: %u triangles, positions within %.3g (bound %.3g), normals %.3g (%.3g), uv %.3g (%.3g)\n", what,
           b->triangle_count, worst, tol.pos, worst_n, tol.nrm, worst_uv, tol.uv);
    return worst;
}

static double extent(const radm_scene *s)
{
    double e = 0;
    for (int c = 0; c < 3; c++) e = fmax(e, (double)s->bounds_max[c] - s->bounds_min[c]);
    return e;
}

/* One step of a normalized signed grid of `bits` bits over [-1, 1]: what a
 * component quantized to that many bits (glTF-Transform's quantize, the
 * octahedral filter) can move by, with room for the rounding either side. */
static double step(int bits) { return 2.0 / (double)((1 << (bits - 1)) - 1); }

/* Positions quantized to `bits` over a mesh's box (at most the scene's
 * extent) and back through the node's transform in float. */
static double position_bound(const radm_scene *s, int bits) { return extent(s) * step(bits) + 1e-6 * extent(s); }

/* ---- files from glTF-Transform --------------------------------------------- */

static void compare_files(const char *original, const char *copy, tolerance tol)
{
    radm_error err;
    radm_scene *a = load(original, &err);
    CHECK_MSG(a != NULL, "%s: %s", original, err.message);
    radm_scene *b = load(copy, &err);
    CHECK_MSG(b != NULL, "%s: %s at %s", copy, err.message, err.where);
    if (a && b) compare_scenes(copy, a, b, tol);
    radm_scene_free(a);
    radm_scene_free(b);
}

/* The defaults of glTF-Transform 4.3: positions 14 bits, normals 10 (8 with
 * the OCTAHEDRAL filter of meshopt's level high), texture coordinates 12
 * (BoxTextured's stay float: they pass [0, 1]). */
static void test_tools_cornell(void)
{
    const char *plain = RADM_SOURCE_ROOT "/examples/cornell/cornell.gltf";
    if (!REQUIRE(file_exists(TOOLS "cornell-meshopt.glb"), TOOLS "cornell-meshopt.glb", TOOLS_HINT)) return;
    radm_error err;
    radm_scene *a = load(plain, &err);
    CHECK_MSG(a != NULL, "%s", err.message);
    if (!a) return;
    const tolerance exact = {0, 0, 0};
    const tolerance high = {position_bound(a, 14), step(8), 0};
    const tolerance medium = {position_bound(a, 14), step(10), 0};
    radm_scene_free(a);
    compare_files(plain, TOOLS "cornell-lossless.glb", exact);
    compare_files(plain, TOOLS "gltf/cornell-lossless.gltf", exact);
    compare_files(plain, TOOLS "cornell-meshopt.glb", high);
    compare_files(plain, TOOLS "cornell-meshopt-medium.glb", medium);
    compare_files(plain, TOOLS "cornell-quantize.glb", medium);
    /* gltfpack 0.18's defaults: positions 14 bits, normals 8 */
    compare_files(plain, TOOLS "cornell-gltfpack.glb", high);
    compare_files(plain, TOOLS "cornell-gltfpack-cc.glb", high);
}

static void test_tools_box_textured(void)
{
    const char *plain = ASSIMP "BoxTextured-glTF-Binary/BoxTextured.glb";
    if (!REQUIRE(file_exists(plain), plain, ASSIMP_HINT)) return;
    if (!REQUIRE(file_exists(TOOLS "box-meshopt.glb"), TOOLS "box-meshopt.glb", TOOLS_HINT)) return;
    radm_error err;
    radm_scene *a = load(plain, &err);
    CHECK_MSG(a != NULL, "%s", err.message);
    if (!a) return;
    /* glTF-Transform writes the node's rotation again with other digits:
     * float rounding of the transformed values */
    const tolerance rounding = {1e-6 * extent(a), 1e-6, 1e-6};
    const tolerance high = {position_bound(a, 14), step(8), 0};
    const tolerance quant = {position_bound(a, 14), step(10), 0};
    compare_files(plain, TOOLS "box-lossless.glb", rounding);
    compare_files(plain, TOOLS "box-meshopt.glb", high);
    compare_files(plain, TOOLS "box-quantize.glb", quant);
    /* gltfpack quantizes texture coordinates too (12 bits over their range,
     * put back by a KHR_texture_transform) */
    const tolerance pack = {high.pos, high.nrm, uv_extent(a) * step(12)};
    compare_files(plain, TOOLS "box-gltfpack.glb", pack);
    radm_scene_free(a);
}

/* 2CylinderEngine: a node tree with matrices, the meshes quantized in their
 * own boxes and put back by the node transforms glTF-Transform rewrote. Too
 * many triangles to pair up here: the counts (a few become degenerate or
 * stop being so), the bounds and the area. (glTF-Transform also merges the
 * file's identical materials: 34 become 8.) */
static void test_tools_cylinder_engine(void)
{
    const char *plain = ASSIMP "2CylinderEngine-glTF-Binary/2CylinderEngine.glb";
    if (!REQUIRE(file_exists(plain), plain, ASSIMP_HINT)) return;
    if (!REQUIRE(file_exists(TOOLS "cylinder-meshopt.glb"), TOOLS "cylinder-meshopt.glb", TOOLS_HINT)) return;
    radm_error err;
    radm_scene *a = load(plain, &err), *b = load(TOOLS "cylinder-meshopt.glb", &err);
    CHECK_MSG(b != NULL, "%s at %s", err.message, err.where);
    if (a && b) {
        CHECK_MSG(fabs((double)b->triangle_count - a->triangle_count) < 0.001 * a->triangle_count,
                  "meshopt %u vs plain %u triangles", b->triangle_count, a->triangle_count);
        const double bound = position_bound(a, 14);
        for (int c = 0; c < 3; c++) {
            CHECK_NEAR(b->bounds_min[c], a->bounds_min[c], bound);
            CHECK_NEAR(b->bounds_max[c], a->bounds_max[c], bound);
        }
        double area[2] = {0, 0};
        for (int k = 0; k < 2; k++) {
            const radm_scene *s = k ? b : a;
            for (uint32_t t = 0; t < s->triangle_count; t++) {
                const float *p = s->positions + (size_t)t * 9;
                double e1[3], e2[3];
                for (int c = 0; c < 3; c++) e1[c] = p[3 + c] - p[c], e2[c] = p[6 + c] - p[c];
                const double x = e1[1] * e2[2] - e1[2] * e2[1], y = e1[2] * e2[0] - e1[0] * e2[2],
                             z = e1[0] * e2[1] - e1[1] * e2[0];
                area[k] += 0.5 * sqrt(x * x + y * y + z * z);
            }
        }
        CHECK_NEAR(area[1], area[0], 1e-3 * area[0]);
    }
    radm_scene_free(a);
    radm_scene_free(b);
}

/* ---- files made here ------------------------------------------------------- */

typedef struct text {
    char *s;
    size_t n, cap;
} text;

static void put(text *t, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    int k = vsnprintf(NULL, 0, fmt, ap);
    va_end(ap);
    if (t->n + (size_t)k + 1 > t->cap) {
        t->cap = (t->n + (size_t)k + 1) * 2;
        t->s = realloc(t->s, t->cap);
    }
    va_start(ap, fmt);
    vsnprintf(t->s + t->n, (size_t)k + 1, fmt, ap);
    va_end(ap);
    t->n += (size_t)k;
}

typedef struct bytes {
    unsigned char *p;
    size_t n;
} bytes;

static void append(bytes *b, const void *data, size_t n)
{
    b->p = realloc(b->p, b->n + n + 4);
    memcpy(b->p + b->n, data, n);
    b->n += n;
    while (b->n % 4) b->p[b->n++] = 0;
}

/* A 20 x 20 grid bent into a hill (400 vertices: two attribute blocks),
 * normals, texture coordinates, 722 triangles. */
#define GRID 20
#define NV   (GRID * GRID)
#define NI   ((GRID - 1) * (GRID - 1) * 6)

typedef struct grid {
    float pos[NV * 3], nrm[NV * 3], uv[NV * 2];
    uint32_t idx[NI];
} grid;

static void make_grid(grid *g)
{
    for (int y = 0; y < GRID; y++)
        for (int x = 0; x < GRID; x++) {
            const int v = y * GRID + x;
            const double u = x / (GRID - 1.0), w = y / (GRID - 1.0);
            const double h = 0.3 * sin(3.0 * u) * cos(2.0 * w);
            const double dx = 0.9 * cos(3.0 * u) * cos(2.0 * w), dy = -0.6 * sin(3.0 * u) * sin(2.0 * w);
            const double l = sqrt(dx * dx + dy * dy + 1.0);
            g->pos[v * 3] = (float)u, g->pos[v * 3 + 1] = (float)w, g->pos[v * 3 + 2] = (float)h;
            g->nrm[v * 3] = (float)(-dx / l), g->nrm[v * 3 + 1] = (float)(-dy / l), g->nrm[v * 3 + 2] = (float)(1 / l);
            g->uv[v * 2] = (float)(2.0 * u), g->uv[v * 2 + 1] = (float)(1.0 - w);
        }
    int k = 0;
    for (int y = 0; y + 1 < GRID; y++)
        for (int x = 0; x + 1 < GRID; x++) {
            const uint32_t a = (uint32_t)(y * GRID + x), b = a + 1, c = a + GRID, d = c + 1;
            const uint32_t q[6] = {a, b, d, a, d, c};
            for (int i = 0; i < 6; i++) g->idx[k++] = q[i];
        }
}

/* How a file is made: compressed (ext) or not, the filters, the index mode,
 * and at most one hostile change. */
typedef struct variant {
    const char *ext;           /* NULL: plain float data in the BIN chunk */
    int oct_normals;           /* NORMAL: OCTAHEDRAL, 8 bits, normalized BYTE in 4 bytes */
    int exp_uv;                /* TEXCOORD_0: EXPONENTIAL with this many mantissa bits */
    int indices_mode;          /* INDICES and 4-byte indices instead of TRIANGLES and 2-byte */
    int view;                  /* the view the changes below apply to */
    const char *key, *value;   /* in that view's extension object: replaced or added */
    const char *pkey, *pvalue; /* in the bufferView itself */
    size_t cut;                /* bytes cut from the end of its stream */
    int header;                /* > 0: its stream's first byte */
    const char *required;      /* one more entry of extensionsRequired */
    int plain_fallback;        /* a view without the extension in the fallback buffer */
    int image;                 /* an image in view 0 */
    int stray_buffer;          /* a buffer with no uri past the BIN chunk, used by a plain view */
} variant;

static size_t encode(radm_meshopt_mode mode, const void *data, size_t count, size_t stride, unsigned char **out)
{
    size_t cap, n;
    if (mode == RADM_MESHOPT_ATTRIBUTES) {
        cap = meshopt_encodeVertexBufferBound(count, stride);
        *out = malloc(cap);
        n = meshopt_encodeVertexBuffer(*out, cap, data, count, stride);
    } else {
        cap = mode == RADM_MESHOPT_TRIANGLES ? meshopt_encodeIndexBufferBound(count, NV)
                                             : meshopt_encodeIndexSequenceBound(count, NV);
        *out = malloc(cap);
        n = mode == RADM_MESHOPT_TRIANGLES ? meshopt_encodeIndexBuffer(*out, cap, data, count)
                                           : meshopt_encodeIndexSequence(*out, cap, data, count);
    }
    CHECK(n > 0);
    return n;
}

/* One view's key/value pairs with the variant's change applied. */
static void object(text *t, const char *const *kv, int n, const char *key, const char *value)
{
    int replaced = 0;
    put(t, "{");
    for (int i = 0; i < n; i++) {
        const int mine = key && strcmp(kv[2 * i], key) == 0;
        put(t, "%s\"%s\":%s", i ? "," : "", kv[2 * i], mine ? value : kv[2 * i + 1]);
        replaced |= mine;
    }
    if (key && !replaced) put(t, ",\"%s\":%s", key, value);
}

static void write_glb(const char *path, const grid *g, const variant *v)
{
    /* the views' decoded bytes */
    int8_t oct[NV * 4];
    uint32_t uvexp[NV * 2];
    uint16_t idx16[NI];
    if (v->oct_normals) {
        float n4[NV * 4];
        for (int i = 0; i < NV; i++) {
            for (int c = 0; c < 3; c++) n4[i * 4 + c] = g->nrm[i * 3 + c];
            n4[i * 4 + 3] = 0;
        }
        meshopt_encodeFilterOct(oct, NV, 4, 8, n4);
    }
    if (v->exp_uv) meshopt_encodeFilterExp(uvexp, NV, 8, v->exp_uv, g->uv);
    for (int i = 0; i < NI; i++) idx16[i] = (uint16_t)g->idx[i];
    const void *data[4] = {g->pos, v->oct_normals ? (const void *)oct : g->nrm, v->exp_uv ? (const void *)uvexp : g->uv,
                           v->indices_mode ? (const void *)g->idx : idx16};
    const size_t count[4] = {NV, NV, NV, NI};
    const size_t stride[4] = {12, v->oct_normals ? 4u : 12u, 8, v->indices_mode ? 4u : 2u};
    const radm_meshopt_mode mode[4] = {RADM_MESHOPT_ATTRIBUTES, RADM_MESHOPT_ATTRIBUTES, RADM_MESHOPT_ATTRIBUTES,
                                       v->indices_mode ? RADM_MESHOPT_INDICES : RADM_MESHOPT_TRIANGLES};
    const char *filter[4] = {NULL, v->oct_normals ? "\"OCTAHEDRAL\"" : NULL, v->exp_uv ? "\"EXPONENTIAL\"" : NULL,
                             NULL};
    const char *mode_name[3] = {"\"ATTRIBUTES\"", "\"TRIANGLES\"", "\"INDICES\""};
    bytes bin = {NULL, 0};
    text views = {NULL, 0, 0};
    size_t fallback = 0;
    for (int i = 0; i < 4; i++) {
        char buffer[16], off[32], len[32], st[16], cnt[16], eoff[32], elen[32];
        const size_t raw = count[i] * stride[i];
        snprintf(buffer, sizeof buffer, "%d", v->ext ? 1 : 0);
        snprintf(off, sizeof off, "%zu", v->ext ? fallback : bin.n);
        snprintf(len, sizeof len, "%zu", raw);
        snprintf(st, sizeof st, "%zu", stride[i]);
        snprintf(cnt, sizeof cnt, "%zu", count[i]);
        const char *kv[12] = {"buffer", buffer, "byteOffset", off, "byteLength", len, "byteStride", st};
        const int pn = i < 3 ? 4 : 3;
        put(&views, "%s", i ? "," : "");
        object(&views, kv, pn, v->view == i ? v->pkey : NULL, v->pvalue);
        if (!v->ext) {
            append(&bin, data[i], raw);
            put(&views, "}");
            continue;
        }
        unsigned char *enc; /* the index encoders take 4-byte indices, whatever they decode to */
        size_t n = encode(mode[i], i == 3 ? (const void *)g->idx : data[i], count[i], stride[i], &enc);
        if (v->view == i && v->header > 0) enc[0] = (unsigned char)v->header;
        if (v->view == i) n -= v->cut;
        snprintf(eoff, sizeof eoff, "%zu", bin.n);
        snprintf(elen, sizeof elen, "%zu", n);
        append(&bin, enc, n);
        free(enc);
        const char *ekv[14] = {"buffer", "0",     "byteOffset", eoff,   "byteLength",       elen,     "byteStride",
                               st,       "count", cnt,          "mode", mode_name[mode[i]], "filter", filter[i]};
        put(&views, ",\"extensions\":{\"%s\":", v->ext);
        object(&views, ekv, filter[i] ? 7 : 6, v->view == i ? v->key : NULL, v->value);
        put(&views, "}}}");
        fallback += raw;
    }
    if (v->plain_fallback) put(&views, ",{\"buffer\":1,\"byteLength\":4}");
    if (v->stray_buffer) put(&views, ",{\"buffer\":%d,\"byteLength\":4}", v->ext ? 2 : 1);
    text j = {NULL, 0, 0};
    put(&j, "{\"asset\":{\"version\":\"2.0\"},");
    if (v->ext || v->required) {
        const char *names[2] = {v->ext, v->required};
        for (int k = 0; k < 2; k++) {
            put(&j, "\"%s\":[", k ? "extensionsRequired" : "extensionsUsed");
            for (int e = 0, first = 1; e < 2; e++)
                if (names[e]) put(&j, "%s\"%s\"", first ? "" : ",", names[e]), first = 0;
            put(&j, "],");
        }
    }
    put(&j,
        "\"scene\":0,\"scenes\":[{\"nodes\":[0]}],\"nodes\":[{\"mesh\":0,\"translation\":[1,2,3]}],"
        "\"materials\":[{\"name\":\"hill\",\"pbrMetallicRoughness\":{\"baseColorFactor\":[0.5,0.6,0.7,1],"
        "\"metallicFactor\":0}}],"
        "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0,\"NORMAL\":1,\"TEXCOORD_0\":2},"
        "\"indices\":3,\"material\":0}]}],");
    put(&j,
        "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":%d,\"type\":\"VEC3\"},"
        "{\"bufferView\":1,\"componentType\":%d,%s\"count\":%d,\"type\":\"VEC3\"},"
        "{\"bufferView\":2,\"componentType\":5126,\"count\":%d,\"type\":\"VEC2\"},"
        "{\"bufferView\":3,\"componentType\":%d,\"count\":%d,\"type\":\"SCALAR\"}],",
        NV, v->oct_normals ? 5120 : 5126, v->oct_normals ? "\"normalized\":true," : "", NV, NV,
        v->indices_mode ? 5125 : 5123, NI);
    if (v->image) put(&j, "\"images\":[{\"bufferView\":0,\"mimeType\":\"image/png\"}],");
    put(&j, "\"bufferViews\":[%s],\"buffers\":[{\"byteLength\":%zu}", views.s, bin.n);
    if (v->ext) put(&j, ",{\"byteLength\":%zu,\"extensions\":{\"%s\":{\"fallback\":true}}}", fallback + 4, v->ext);
    if (v->stray_buffer) put(&j, ",{\"byteLength\":99999}");
    put(&j, "]}");
    while (j.n % 4) put(&j, " ");
    FILE *f = fopen(path, "wb");
    CHECK_MSG(f != NULL, "cannot write %s", path);
    if (f) {
        const uint32_t head[5] = {0x46546C67u, 2, (uint32_t)(12 + 8 + j.n + 8 + bin.n), (uint32_t)j.n, 0x4E4F534Au};
        const uint32_t chunk[2] = {(uint32_t)bin.n, 0x004E4942u};
        fwrite(head, 4, 5, f);
        fwrite(j.s, 1, j.n, f);
        fwrite(chunk, 4, 2, f);
        fwrite(bin.p, 1, bin.n, f);
        fclose(f);
    }
    free(j.s);
    free(views.s);
    free(bin.p);
}

/* Lossless: every mode, both index sizes, both extension names: the scene
 * of the plain file bit for bit. The filters: normals within the
 * octahedral step of 8 bits (renormalized after), texture coordinates
 * within a step of EXPONENTIAL's 15-bit mantissa under the pair's shared
 * exponent (frexp of the largest, 2.0: 2, so 2^(2 - 14); twice the
 * rounding). */
static void test_meshopt_modes_and_filters(void)
{
    grid *g = malloc(sizeof *g);
    make_grid(g);
    mkdir("meshopt-made", 0777);
    const variant plain = {0};
    write_glb("meshopt-made/plain.glb", g, &plain);
    const tolerance exact = {0, 0, 0};
    struct {
        const char *name;
        variant v;
        tolerance tol;
    } cases[] = {
        {"meshopt-made/triangles.glb", {.ext = "EXT_meshopt_compression"}, exact},
        {"meshopt-made/indices.glb", {.ext = "EXT_meshopt_compression", .indices_mode = 1}, exact},
        {"meshopt-made/khr.glb", {.ext = "KHR_meshopt_compression", .indices_mode = 1}, exact},
        {"meshopt-made/filters.glb",
         {.ext = "EXT_meshopt_compression", .oct_normals = 1, .exp_uv = 15},
         {0, step(8), ldexp(1.0, 2 - 14)}},
    };
    radm_error err;
    radm_scene *a = load("meshopt-made/plain.glb", &err);
    CHECK_MSG(a != NULL, "plain.glb: %s at %s", err.message, err.where);
    if (a) {
        CHECK_EQ_INT(a->triangle_count, NI / 3);
        CHECK_NEAR(a->bounds_min[0], 1.0, 1e-6); /* the node's translation */
        CHECK_NEAR(a->bounds_max[1], 3.0, 1e-6);
    }
    for (size_t i = 0; i < sizeof cases / sizeof cases[0] && a; i++) {
        write_glb(cases[i].name, g, &cases[i].v);
        radm_scene *b = load(cases[i].name, &err);
        CHECK_MSG(b != NULL, "%s: %s at %s", cases[i].name, err.message, err.where);
        if (b) compare_scenes(cases[i].name, a, b, cases[i].tol);
        radm_scene_free(b);
    }
    radm_scene_free(a);
    free(g);
}

static void expect_refused(const char *path, radm_result code, const char *where)
{
    radm_error err;
    radm_scene *s = load(path, &err);
    CHECK_MSG(s == NULL, "%s was accepted", path);
    radm_scene_free(s);
    CHECK_EQ_STR(err.file, path);
    CHECK_MSG(err.code == code, "%s: code %d (%s), want %d: %s", path, err.code, radm_result_string(err.code), code,
              err.message);
    CHECK_MSG(strcmp(err.where, where) == 0, "%s: place \"%s\", want \"%s\" (%s)", path, err.where, where, err.message);
    CHECK_MSG(err.message[0] && !strchr(err.message, '\n'), "%s: message \"%s\"", path, err.message);
}

/* Each refused with its place, never a crash or an allocation the size a
 * count claims (meshoptimizer asserts its preconditions: a stride it does
 * not take aborted the process). Written to meshopt-bad/ for the CLI tests
 * (tests/gltf/CMakeLists.txt: gltf_info_rejects_meshopt_*). */
static void test_meshopt_hostile(void)
{
    grid *g = malloc(sizeof *g);
    make_grid(g);
    mkdir("meshopt-bad", 0777);
#define EXT "EXT_meshopt_compression"
#define V0  "/bufferViews/0/extensions/" EXT
#define V1  "/bufferViews/1/extensions/" EXT
#define V3  "/bufferViews/3/extensions/" EXT
    struct {
        const char *name;
        variant v;
        radm_result code;
        const char *where;
    } cases[] = {
        {"truncated", {.ext = EXT, .view = 0, .cut = 8}, RADM_ERROR_TRUNCATED, V0},
        {"bad_header", {.ext = EXT, .view = 0, .header = 0x42}, RADM_ERROR_MALFORMED, V0},
        {"attr_stride",
         {.ext = EXT, .view = 0, .key = "byteStride", .value = "6"},
         RADM_ERROR_MALFORMED,
         V0 "/byteStride"},
        {"attr_stride_260",
         {.ext = EXT, .view = 0, .key = "byteStride", .value = "260"},
         RADM_ERROR_MALFORMED,
         V0 "/byteStride"},
        {"tri_count", {.ext = EXT, .view = 3, .key = "count", .value = "7"}, RADM_ERROR_MALFORMED, V3 "/count"},
        {"tri_stride",
         {.ext = EXT, .view = 3, .key = "byteStride", .value = "1"},
         RADM_ERROR_MALFORMED,
         V3 "/byteStride"},
        {"idx_stride",
         {.ext = EXT, .indices_mode = 1, .view = 3, .key = "byteStride", .value = "3"},
         RADM_ERROR_MALFORMED,
         V3 "/byteStride"},
        {"idx_filter",
         {.ext = EXT, .view = 3, .key = "filter", .value = "\"EXPONENTIAL\""},
         RADM_ERROR_MALFORMED,
         V3 "/filter"},
        {"oct_stride",
         {.ext = EXT, .view = 1, .key = "filter", .value = "\"OCTAHEDRAL\""},
         RADM_ERROR_MALFORMED,
         V1 "/byteStride"},
        {"quat_stride",
         {.ext = EXT, .view = 1, .key = "filter", .value = "\"QUATERNION\""},
         RADM_ERROR_MALFORMED,
         V1 "/byteStride"},
        {"ext_color",
         {.ext = EXT, .view = 1, .key = "filter", .value = "\"COLOR\""},
         RADM_ERROR_MALFORMED,
         V1 "/filter"},
        {"bad_mode", {.ext = EXT, .view = 0, .key = "mode", .value = "\"STRIPS\""}, RADM_ERROR_MALFORMED, V0 "/mode"},
        {"too_many",
         {.ext = EXT, .view = 0, .key = "count", .value = "1000000"},
         RADM_ERROR_TRUNCATED,
         V0 "/byteLength"},
        {"over_limit", {.ext = EXT, .view = 0, .key = "count", .value = "67108865"}, RADM_ERROR_TOO_LARGE, V0 "/count"},
        {"parent_length",
         {.ext = EXT, .view = 0, .pkey = "byteLength", .pvalue = "4788"},
         RADM_ERROR_INCONSISTENT,
         "/bufferViews/0/byteLength"},
        {"parent_stride",
         {.ext = EXT, .view = 0, .pkey = "byteStride", .pvalue = "16"},
         RADM_ERROR_INCONSISTENT,
         "/bufferViews/0/byteStride"},
        {"ext_range", {.ext = EXT, .view = 0, .key = "byteOffset", .value = "100000"}, RADM_ERROR_TRUNCATED, V0},
        {"ext_in_fallback", {.ext = EXT, .view = 0, .key = "buffer", .value = "1"}, RADM_ERROR_MALFORMED, V0 "/buffer"},
        {"plain_fallback", {.ext = EXT, .plain_fallback = 1}, RADM_ERROR_MALFORMED, "/bufferViews/4/buffer"},
        {"image", {.ext = EXT, .image = 1}, RADM_ERROR_UNSUPPORTED, "/images/0/bufferView"},
        {"required", {.ext = EXT, .required = "KHR_texture_basisu"}, RADM_ERROR_UNSUPPORTED, "/extensionsRequired/1"},
        /* a buffer tinygltf 2.7 fails on ("Invalid `byteLength'"): the
         * unsupported extension is named first */
        {"required_first",
         {.required = "KHR_texture_basisu", .stray_buffer = 1},
         RADM_ERROR_UNSUPPORTED,
         "/extensionsRequired/0"},
        {"khr_v1",
         {.ext = "KHR_meshopt_compression", .view = 0, .header = 0xA1},
         RADM_ERROR_UNSUPPORTED,
         "/bufferViews/0/extensions/KHR_meshopt_compression"},
        {"khr_color",
         {.ext = "KHR_meshopt_compression", .view = 1, .key = "filter", .value = "\"COLOR\""},
         RADM_ERROR_UNSUPPORTED,
         "/bufferViews/1/extensions/KHR_meshopt_compression/filter"},
    };
    for (size_t i = 0; i < sizeof cases / sizeof cases[0]; i++) {
        char path[128];
        snprintf(path, sizeof path, "meshopt-bad/%s.glb", cases[i].name);
        write_glb(path, g, &cases[i].v);
        expect_refused(path, cases[i].code, cases[i].where);
    }
    free(g);
}

/* The decoder alone: the QUATERNION filter (no attribute the importer
 * reads uses it: animations), and the smallest stream of each mode, which
 * the count bound must let through while refusing one element more. */
static void test_decoder_quaternion_and_bounds(void)
{
    enum { N = 100 };
    float q[N * 4];
    for (int i = 0; i < N; i++) {
        double a = 0.1 * i, b = 0.07 * i, c = 0.03 * i;
        double w = cos(a) * cos(b), x = sin(a) * cos(c), y = sin(b) * cos(a), z = sin(c) * sin(a);
        double l = sqrt(w * w + x * x + y * y + z * z);
        q[i * 4] = (float)(x / l), q[i * 4 + 1] = (float)(y / l), q[i * 4 + 2] = (float)(z / l),
              q[i * 4 + 3] = (float)(w / l);
    }
    int16_t enc[N * 4], dec[N * 4];
    meshopt_encodeFilterQuat(enc, N, 8, 12, q);
    unsigned char *s;
    size_t n = encode(RADM_MESHOPT_ATTRIBUTES, enc, N, 8, &s);
    radm_meshopt_problem p;
    CHECK(radm_meshopt_check(RADM_MESHOPT_ATTRIBUTES, RADM_MESHOPT_FILTER_QUATERNION, N, 8, n, &p) == 0);
    CHECK(radm_meshopt_decode(dec, RADM_MESHOPT_ATTRIBUTES, RADM_MESHOPT_FILTER_QUATERNION, N, 8, s, n, &p) == 0);
    free(s);
    double worst = 0;
    for (int i = 0; i < N; i++) {
        double same = 0, flip = 0; /* q and -q are the same rotation */
        for (int c = 0; c < 4; c++) {
            same = fmax(same, fabs(dec[i * 4 + c] / 32767.0 - q[i * 4 + c]));
            flip = fmax(flip, fabs(dec[i * 4 + c] / 32767.0 + q[i * 4 + c]));
        }
        worst = fmax(worst, fmin(same, flip));
    }
    CHECK_MSG(worst <= step(12), "quaternions within %g, bound %g", worst, step(12));

    static const uint32_t zeros[4 * 256];
    for (size_t stride = 4; stride <= 16; stride += 12)
        for (size_t count = 64; count <= 256; count *= 4) {
            n = encode(RADM_MESHOPT_ATTRIBUTES, zeros, count, stride, &s);
            CHECK_MSG(radm_meshopt_check(RADM_MESHOPT_ATTRIBUTES, RADM_MESHOPT_FILTER_NONE, count, stride, n, &p) == 0,
                      "%zu zero elements of %zu bytes in %zu: %s", count, stride, n, p.message);
            CHECK_MSG(radm_meshopt_check(RADM_MESHOPT_ATTRIBUTES, RADM_MESHOPT_FILTER_NONE, count + 1, stride, n - 1,
                                         &p) != 0,
                      "%zu bytes were taken for %zu elements", n - 1, count + 1);
            free(s);
        }
    const uint32_t tri[6] = {0, 1, 2, 2, 1, 3};
    n = encode(RADM_MESHOPT_TRIANGLES, tri, 6, 4, &s);
    CHECK(radm_meshopt_check(RADM_MESHOPT_TRIANGLES, RADM_MESHOPT_FILTER_NONE, 6, 4, n, &p) == 0);
    free(s);
    n = encode(RADM_MESHOPT_INDICES, tri, 6, 4, &s);
    CHECK(radm_meshopt_check(RADM_MESHOPT_INDICES, RADM_MESHOPT_FILTER_NONE, 6, 4, n, &p) == 0);
    free(s);
    CHECK(radm_meshopt_check(RADM_MESHOPT_INDICES, RADM_MESHOPT_FILTER_NONE, 100, 4, 50, &p) != 0);
    CHECK_EQ_STR(p.property, "byteLength");
}

/* ---- KHR_mesh_quantization -------------------------------------------------- */

/* Three vertices of one triangle, each attribute in its own 4-byte aligned
 * view, written as the component type asks; the node scales by 2 and moves
 * by (1, 0, 0). */
typedef struct quant_file {
    int pos_type, pos_norm, nrm_type, nrm_norm, uv_type, uv_norm;
    double pos[9], nrm[9], uv[6]; /* the values as stored (integers when not float) */
} quant_file;

static size_t component_size(int type)
{
    return type == 5126 || type == 5125 ? 4 : type == 5122 || type == 5123 ? 2 : 1;
}

static size_t put_values(uint8_t *out, const double *v, int n, int comps, int type)
{
    const size_t cs = component_size(type), elem = ((size_t)comps * cs + 3) & ~(size_t)3;
    memset(out, 0, elem * (size_t)(n / comps));
    for (int i = 0; i < n; i++) {
        uint8_t *p = out + (size_t)(i / comps) * elem + (size_t)(i % comps) * cs;
        if (type == 5126) {
            float f = (float)v[i];
            memcpy(p, &f, 4);
        } else if (cs == 2) {
            uint16_t s = (uint16_t)(int32_t)v[i];
            memcpy(p, &s, 2);
        } else {
            *p = (uint8_t)(int32_t)v[i];
        }
    }
    return elem;
}

static void write_quant(const char *path, const quant_file *q)
{
    uint8_t buf[256];
    size_t at = 0, off[3], stride[3];
    stride[0] = put_values(buf, q->pos, 9, 3, q->pos_type), off[0] = 0, at = 3 * stride[0];
    off[1] = at, stride[1] = put_values(buf + at, q->nrm, 9, 3, q->nrm_type), at += 3 * stride[1];
    off[2] = at, stride[2] = put_values(buf + at, q->uv, 6, 2, q->uv_type), at += 3 * stride[2];
    char b64[400], j[4096];
    base64(buf, at, b64);
    snprintf(j, sizeof j,
             "{\"asset\":{\"version\":\"2.0\"},\"extensionsUsed\":[\"KHR_mesh_quantization\"],"
             "\"extensionsRequired\":[\"KHR_mesh_quantization\"],\"scenes\":[{\"nodes\":[0]}],"
             "\"nodes\":[{\"mesh\":0,\"scale\":[2,2,2],\"translation\":[1,0,0]}],"
             "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0,\"NORMAL\":1,\"TEXCOORD_0\":2}}]}],"
             "\"buffers\":[{\"byteLength\":%zu,\"uri\":\"data:application/octet-stream;base64,%s\"}],"
             "\"bufferViews\":[{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu,\"byteStride\":%zu},"
             "{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu,\"byteStride\":%zu},"
             "{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu,\"byteStride\":%zu}],"
             "\"accessors\":[{\"bufferView\":0,\"componentType\":%d,\"normalized\":%s,\"count\":3,\"type\":\"VEC3\"},"
             "{\"bufferView\":1,\"componentType\":%d,\"normalized\":%s,\"count\":3,\"type\":\"VEC3\"},"
             "{\"bufferView\":2,\"componentType\":%d,\"normalized\":%s,\"count\":3,\"type\":\"VEC2\"}]}",
             at, b64, off[0], 3 * stride[0], stride[0], off[1], 3 * stride[1], stride[1], off[2], 3 * stride[2],
             stride[2], q->pos_type, q->pos_norm ? "true" : "false", q->nrm_type, q->nrm_norm ? "true" : "false",
             q->uv_type, q->uv_norm ? "true" : "false");
    FILE *f = fopen(path, "wb");
    CHECK(f != NULL);
    if (!f) return;
    fputs(j, f);
    fclose(f);
}

/* glTF's rule for a normalized integer: unsigned c / (2^n - 1), signed
 * max(c / (2^(n-1) - 1), -1); not normalized: the integer itself. */
static double dequantize(double c, int type, int norm)
{
    if (!norm || type == 5126) return c;
    const double m = type == 5120 ? 127 : type == 5121 ? 255 : type == 5122 ? 32767 : 65535;
    return fmax(c / m, -1.0);
}

/* Every componentType and normalized flag KHR_mesh_quantization's table
 * allows for POSITION, NORMAL and TEXCOORD_n gives the value glTF's rule
 * says, through the node's transform; the combinations it does not allow
 * are refused with the accessor named. */
static void test_quantization_types(void)
{
    static const int types[4] = {5120, 5121, 5122, 5123};
    const double pos_signed[9] = {-100, -3, 0, 50, -3, 0, -100, 120, 7};
    const double pos_unsigned[9] = {0, 3, 0, 200, 3, 0, 0, 250, 7};
    const double nrm_ints[9] = {0, 0, 127, 0, 0, 127, 0, 0, 127};
    const double uv_ints[6] = {0, 0, 100, 0, 0, 60};
    int checked = 0;
    for (int pt = 0; pt < 4; pt++)
        for (int pn = 0; pn < 2; pn++)
            for (int ut = 0; ut < 4; ut++)
                for (int un = 0; un < 2; un++) {
                    quant_file q = {types[pt], pn, pt % 2 ? 5122 : 5120, 1, types[ut], un, {0}, {0}, {0}};
                    const int sgn = types[pt] == 5120 || types[pt] == 5122;
                    memcpy(q.pos, sgn ? pos_signed : pos_unsigned, sizeof q.pos);
                    for (int i = 0; i < 9; i++) q.nrm[i] = nrm_ints[i] * (q.nrm_type == 5122 ? 258 : 1);
                    memcpy(q.uv, uv_ints, sizeof q.uv);
                    write_quant("quant.gltf", &q);
                    radm_error err;
                    radm_scene *s = load("quant.gltf", &err);
                    CHECK_MSG(s != NULL, "position %d/%d, uv %d/%d: %s at %s", types[pt], pn, types[ut], un,
                              err.message, err.where);
                    if (!s) continue;
                    CHECK_EQ_INT(s->triangle_count, 1);
                    for (int k = 0; k < 3 && s->triangle_count == 1; k++) {
                        for (int c = 0; c < 3; c++) {
                            const double want = 2.0 * dequantize(q.pos[k * 3 + c], q.pos_type, pn) + (c == 0 ? 1 : 0);
                            CHECK_NEAR(s->positions[k * 3 + c], want, 1e-6 * fmax(1.0, fabs(want)));
                            CHECK_NEAR(s->normals[k * 3 + c], c == 2 ? 1.0 : 0.0, 1e-6);
                        }
                        for (int c = 0; c < 2; c++)
                            CHECK_NEAR(s->uv[0][k * 2 + c], dequantize(q.uv[k * 2 + c], q.uv_type, un), 1e-6);
                    }
                    radm_scene_free(s);
                    checked++;
                }
    CHECK_EQ_INT(checked, 64);
    /* refused: NORMAL not normalized or unsigned, an UNSIGNED_INT position */
    const quant_file bad[3] = {
        {5126, 0, 5120, 0, 5126, 0, {0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 0, 127, 0, 0, 127, 0, 0, 127}, {0}},
        {5126, 0, 5121, 1, 5126, 0, {0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 0, 127, 0, 0, 127, 0, 0, 127}, {0}},
        {5125, 0, 5126, 0, 5126, 0, {0, 0, 0, 1, 0, 0, 0, 1, 0}, {0, 0, 1, 0, 0, 1, 0, 0, 1}, {0}},
    };
    for (int i = 0; i < 3; i++) {
        write_quant("quant_bad.gltf", &bad[i]);
        expect_refused("quant_bad.gltf", RADM_ERROR_MALFORMED,
                       i < 2 ? "/accessors/1/componentType" : "/accessors/0/componentType");
    }
}

RADM_TESTS(test_tools_cornell, test_tools_box_textured, test_tools_cylinder_engine, test_meshopt_modes_and_filters,
           test_meshopt_hostile, test_decoder_quaternion_and_bounds, test_quantization_types)
