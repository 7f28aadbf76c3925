// The C++ shim behind radm_scene.h: tinygltf parses the JSON and loads the
// buffers, meshoptimizer decodes EXT_meshopt_compression's bufferViews
// (meshopt_views.cpp), Draco decodes KHR_draco_mesh_compression, OpenImageIO
// decodes the images (tinygltf's stb path is bypassed through SetImageLoader,
// which only keeps the encoded bytes). Everything a file says is checked here
// before it is used: tinygltf 2.7 parses, but does not bound accessors,
// indices or the node graph. The one entry point catches every exception.
#include "radm_gltf_limits.h"
#include "radm_gltf_import.h"

#include "gltf_json.hpp"
#include "meshopt_views.hpp"
#include "radm/container.h"

#include <tiny_gltf.h>

#include <draco/compression/decode.h>
#include <draco/core/decoder_buffer.h>
#include <OpenImageIO/filesystem.h>
#include <OpenImageIO/imageio.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <iterator>
#include <limits>
#include <map>
#include <set>
#include <memory>
#include <new>
#include <string>
#include <vector>

namespace
{

// Counts past these are refused before anything is allocated for them: a
// scene this pipeline can bake is far below, and a hostile count must not
// turn into a multi-gigabyte allocation.
const uint64_t kMaxVertices = 1u << 26;
const uint64_t kMaxTriangles = 1u << 26;
// EXT_meshopt_compression's bufferViews decode to at most this many bytes
// together: the most a buffer file may hold (gltf_json.cpp's kMaxFileBytes),
// and the codec's ratio bounds each view by its stream first (at most 64
// decoded bytes per stream byte: meshopt_decode.c).
const uint64_t kMaxDecodedBytes = 1ull << 31;
// The texel, primitive and node limits are the process's policy
// (radm_gltf_limits.h; defaults 2^26 texels an image, 2^27 together, 2^19
// drawn primitives, 2^20 nodes): one 8192^2 PNG of 275 KB used by four
// textures took the plan past 120 s and 4.3 GB; 10^6 nodes of a 12-triangle
// mesh each past 120 s and 2.5 GB.
const int kMaxNodeDepth = 1024;
// World coordinates beyond this (metres) are refused where they are made:
// the bake's voxel arithmetic and the renderers' rays are in float, and a
// scene 1e30 across passed the plan to fail deep in the bake (or abort
// Embree's ray checks) with no place named. 1e12 m is 7 astronomical units.
const double kMaxCoordinate = 1e12;

using radm_gltf::fail;
using radm_gltf::Failure;

std::string ptr(const char *a, size_t i) { return std::string("/") + a + "/" + std::to_string(i); }

struct Mat4 {
    double m[16]; // column-major
};

Mat4 identity()
{
    Mat4 r{};
    r.m[0] = r.m[5] = r.m[10] = r.m[15] = 1.0;
    return r;
}

Mat4 mul(const Mat4 &a, const Mat4 &b)
{
    Mat4 r{};
    for (int c = 0; c < 4; c++)
        for (int row = 0; row < 4; row++) {
            double s = 0;
            for (int k = 0; k < 4; k++) s += a.m[k * 4 + row] * b.m[c * 4 + k];
            r.m[c * 4 + row] = s;
        }
    return r;
}

struct Loader {
    const char *path;
    const radm_scene_load_options *opts;
    tinygltf::Model model;
    std::vector<std::vector<unsigned char>> encoded;               // per image, as tinygltf read it
    std::string base;                                              // the glTF's folder (relative URIs)
    std::map<std::pair<size_t, size_t>, int> draco_index_accessor; // (mesh, primitive) -> indices

    // The flattened output.
    std::vector<float> pos, nrm, uv[2], col;
    bool has_uv[2] = {false, false}, has_col = false;
    std::vector<uint32_t> mat, node, mesh, prim;
    std::vector<radm_material> materials;
    std::vector<radm_texture> textures;
    std::vector<int> texture_map[2]; // glTF texture -> index in textures, -1 not yet: [0] linear, [1] sRGB colour
    std::vector<radm_light> lights;
    std::vector<radm_camera> cameras;
    uint32_t warnings = 0, degenerate = 0, skipped = 0;
    radm_gltf_limits limits;     // the policy in force when the load began
    size_t drawn = 0;            // primitives drawn so far (limits.primitives)
    uint64_t decoded_texels = 0; // limits.texels
    bool need_default_material = false;

    ~Loader()
    {
        for (radm_texture &t : textures) {
            free(t.rgb);
            free(t.alpha); // a load that failed after a cut-out texture leaked its alpha (found by the fuzzer)
        }
    }

    // Warnings are collected and printed once the load ends, one line per
    // kind: a kind met on many primitives (a CAD model with degenerate
    // triangles in every mesh) becomes its count, its total and the first
    // example, instead of a screenful. The same message twice (a mesh
    // instanced by several nodes) counts once.
    struct warning_kind {
        std::string first;
        std::vector<std::string> seen;
        uint64_t total = 0;
    };
    std::map<std::string, warning_kind> pending;
    std::vector<std::string> order;

    void warn(const char *fmt, ...)
#if defined(__GNUC__)
        __attribute__((format(printf, 2, 3)))
#endif
    {
        char buf[512];
        va_list ap;
        va_start(ap, fmt);
        vsnprintf(buf, sizeof buf, fmt, ap);
        va_end(ap);
        note("", 0, buf);
    }

    // kind: what the summary counts (empty: every message its own line);
    // amount: what the summary adds up (triangles dropped, ...).
    void note(const std::string &kind, uint64_t amount, const std::string &msg)
    {
        const std::string key = kind.empty() ? msg : kind;
        auto it = pending.find(key);
        if (it == pending.end()) {
            order.push_back(key);
            it = pending.emplace(key, warning_kind()).first;
            it->second.first = msg;
        }
        warning_kind &w = it->second;
        w.total += amount;
        warnings++;
        if (std::find(w.seen.begin(), w.seen.end(), msg) == w.seen.end()) w.seen.push_back(msg);
    }

    void flush_warnings()
    {
        if (opts && !opts->quiet && opts->warning)
            for (const std::string &key : order) {
                const warning_kind &w = pending[key];
                if (w.seen.size() == 1) {
                    opts->warning(opts->warning_user, path, w.first.c_str());
                } else {
                    char buf[1400];
                    snprintf(buf, sizeof buf, "%zu primitives: %s (%llu in all); the first: %s", w.seen.size(),
                             key.c_str(), (unsigned long long)w.total, w.first.c_str());
                    opts->warning(opts->warning_user, path, buf);
                }
            }
        pending.clear();
        order.clear();
    }

    // ---- accessors -------------------------------------------------------

    static size_t component_size(int type)
    {
        switch (type) {
        case TINYGLTF_COMPONENT_TYPE_BYTE:
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return 1;
        case TINYGLTF_COMPONENT_TYPE_SHORT:
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: return 2;
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT:
        case TINYGLTF_COMPONENT_TYPE_FLOAT: return 4;
        default: return 0;
        }
    }

    static int type_components(int type)
    {
        switch (type) {
        case TINYGLTF_TYPE_SCALAR: return 1;
        case TINYGLTF_TYPE_VEC2: return 2;
        case TINYGLTF_TYPE_VEC3: return 3;
        case TINYGLTF_TYPE_VEC4: return 4;
        default: return 0;
        }
    }

    const tinygltf::Accessor &accessor(int index, const std::string &from)
    {
        if (index < 0 || (size_t)index >= model.accessors.size())
            fail(RADM_ERROR_MALFORMED, from, "accessor %d does not exist (%zu accessors)", index,
                 model.accessors.size());
        return model.accessors[(size_t)index];
    }

    // The bytes of an accessor, bounds-checked against its bufferView and
    // buffer with subtractions so nothing can overflow. Returns the first
    // element and the stride; nullptr (all zeros) when there is no bufferView.
    const unsigned char *accessor_bytes(int index, size_t *stride_out, size_t *elem_out)
    {
        const std::string where = ptr("accessors", (size_t)index);
        const tinygltf::Accessor &a = model.accessors[(size_t)index];
        size_t cs = component_size(a.componentType);
        int nc = type_components(a.type);
        if (!cs || !nc)
            fail(RADM_ERROR_MALFORMED, where, "unsupported componentType %d / type %d", a.componentType, a.type);
        if (a.sparse.isSparse) fail(RADM_ERROR_UNSUPPORTED, where + "/sparse", "sparse accessors are not supported");
        if (a.count > kMaxVertices)
            fail(RADM_ERROR_TOO_LARGE, where + "/count", "count %zu is more than the %llu allowed", a.count,
                 (unsigned long long)kMaxVertices);
        size_t elem = cs * (size_t)nc;
        *elem_out = elem;
        *stride_out = elem;
        if (a.bufferView < 0) return nullptr;
        if ((size_t)a.bufferView >= model.bufferViews.size())
            fail(RADM_ERROR_MALFORMED, where + "/bufferView", "bufferView %d does not exist", a.bufferView);
        const tinygltf::BufferView &bv = model.bufferViews[(size_t)a.bufferView];
        const std::string bwhere = ptr("bufferViews", (size_t)a.bufferView);
        if (bv.buffer < 0 || (size_t)bv.buffer >= model.buffers.size())
            fail(RADM_ERROR_MALFORMED, bwhere + "/buffer", "buffer %d does not exist", bv.buffer);
        const tinygltf::Buffer &b = model.buffers[(size_t)bv.buffer];
        if (bv.byteOffset > b.data.size() || bv.byteLength > b.data.size() - bv.byteOffset)
            fail(RADM_ERROR_TRUNCATED, bwhere, "bytes %zu..%zu lie past the end of buffer %d (%zu bytes)",
                 bv.byteOffset, bv.byteOffset + bv.byteLength, bv.buffer, b.data.size());
        size_t stride = bv.byteStride ? bv.byteStride : elem;
        if (stride < elem)
            fail(RADM_ERROR_MALFORMED, bwhere + "/byteStride", "byteStride %zu is smaller than the element (%zu bytes)",
                 stride, elem);
        *stride_out = stride;
        if (a.count == 0) return b.data.data() + bv.byteOffset;
        if (a.byteOffset > bv.byteLength)
            fail(RADM_ERROR_TRUNCATED, where + "/byteOffset", "byteOffset %zu lies past bufferView %d (%zu bytes)",
                 a.byteOffset, a.bufferView, bv.byteLength);
        size_t room = bv.byteLength - a.byteOffset;
        if (room < elem || (room - elem) / stride < a.count - 1)
            fail(RADM_ERROR_TRUNCATED, where,
                 "%zu elements of %zu bytes (stride %zu) from byte %zu run past bufferView %d "
                 "(%zu bytes)",
                 a.count, elem, stride, a.byteOffset, a.bufferView, bv.byteLength);
        return b.data.data() + bv.byteOffset + a.byteOffset;
    }

    static double read_component(const unsigned char *p, int type, bool normalized)
    {
        switch (type) {
        case TINYGLTF_COMPONENT_TYPE_FLOAT: {
            float f;
            memcpy(&f, p, 4);
            return f;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE: return normalized ? p[0] / 255.0 : p[0];
        case TINYGLTF_COMPONENT_TYPE_BYTE: {
            int8_t v;
            memcpy(&v, p, 1);
            return normalized ? std::max(v / 127.0, -1.0) : v;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT: {
            uint16_t v;
            memcpy(&v, p, 2);
            return normalized ? v / 65535.0 : v;
        }
        case TINYGLTF_COMPONENT_TYPE_SHORT: {
            int16_t v;
            memcpy(&v, p, 2);
            return normalized ? std::max(v / 32767.0, -1.0) : v;
        }
        case TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT: {
            uint32_t v;
            memcpy(&v, p, 4);
            return v;
        }
        default: return 0;
        }
    }

    // Which componentTypes (and normalized flags) an attribute may have:
    // glTF 2.0's table, widened by KHR_mesh_quantization's for POSITION,
    // NORMAL and TEXCOORD_n (read whether or not the file lists it).
    enum class Kind { position, normal, texcoord, color };

    static void check_component(const tinygltf::Accessor &a, Kind kind, const std::string &where,
                                const std::string &from)
    {
        const int t = a.componentType;
        if (t == TINYGLTF_COMPONENT_TYPE_FLOAT) return;
        const bool small = t == TINYGLTF_COMPONENT_TYPE_BYTE || t == TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE ||
                           t == TINYGLTF_COMPONENT_TYPE_SHORT || t == TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT;
        switch (kind) {
        case Kind::position:
        case Kind::texcoord:
            if (small) return;
            fail(RADM_ERROR_MALFORMED, where + "/componentType",
                 "componentType %d where %s needs FLOAT (5126), or BYTE, UNSIGNED_BYTE, SHORT or UNSIGNED_SHORT "
                 "(KHR_mesh_quantization)",
                 t, from.c_str());
        case Kind::normal:
            if ((t == TINYGLTF_COMPONENT_TYPE_BYTE || t == TINYGLTF_COMPONENT_TYPE_SHORT) && a.normalized) return;
            fail(RADM_ERROR_MALFORMED, where + "/componentType",
                 "componentType %d%s where %s needs FLOAT (5126), or normalized BYTE or SHORT "
                 "(KHR_mesh_quantization)",
                 t, a.normalized ? "" : " (not normalized)", from.c_str());
        case Kind::color:
            if (!a.normalized)
                fail(RADM_ERROR_MALFORMED, where + "/normalized", "integer componentType %d must be normalized for %s",
                     t, from.c_str());
        }
    }

    // A vertex attribute as floats, with the accessor type it must have.
    std::vector<float> read_floats(int index, int want_type, Kind kind, const std::string &from)
    {
        const tinygltf::Accessor &a = accessor(index, from);
        const std::string where = ptr("accessors", (size_t)index);
        if (a.type != want_type)
            fail(RADM_ERROR_MALFORMED, where + "/type", "type %d where %s needs %d", a.type, from.c_str(), want_type);
        check_component(a, kind, where, from);
        size_t stride, elem;
        const unsigned char *p = accessor_bytes(index, &stride, &elem);
        int nc = type_components(a.type);
        size_t cs = component_size(a.componentType);
        std::vector<float> out(a.count * (size_t)nc, 0.0f);
        if (!p) return out;
        for (size_t i = 0; i < a.count; i++)
            for (int c = 0; c < nc; c++)
                out[i * (size_t)nc + (size_t)c] =
                    (float)read_component(p + i * stride + (size_t)c * cs, a.componentType, a.normalized);
        return out;
    }

    std::vector<uint32_t> read_indices(int index, size_t vertex_count, const std::string &from)
    {
        const tinygltf::Accessor &a = accessor(index, from);
        const std::string where = ptr("accessors", (size_t)index);
        if (a.type != TINYGLTF_TYPE_SCALAR) fail(RADM_ERROR_MALFORMED, where + "/type", "indices must be SCALAR");
        if (a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_BYTE &&
            a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_SHORT &&
            a.componentType != TINYGLTF_COMPONENT_TYPE_UNSIGNED_INT)
            fail(RADM_ERROR_MALFORMED, where + "/componentType", "indices must be unsigned byte, short or int, not %d",
                 a.componentType);
        size_t stride, elem;
        const unsigned char *p = accessor_bytes(index, &stride, &elem);
        std::vector<uint32_t> out(a.count, 0);
        for (size_t i = 0; p && i < a.count; i++) {
            uint32_t v = (uint32_t)read_component(p + i * stride, a.componentType, false);
            if (v >= vertex_count)
                fail(RADM_ERROR_MALFORMED, where, "index %u (element %zu) is out of range: %zu vertices", v, i,
                     vertex_count);
            out[i] = v;
        }
        return out;
    }

    // ---- primitives ------------------------------------------------------

    struct Geometry {
        size_t vertices = 0;
        std::vector<float> pos, nrm, uv[2], col; /* col: COLOR_0's rgb */
        std::vector<uint32_t> idx;
        bool indexed = false;
    };

    static int attribute(const tinygltf::Primitive &p, const char *name)
    {
        auto it = p.attributes.find(name);
        return it == p.attributes.end() ? -1 : it->second;
    }

    void read_plain(const tinygltf::Primitive &p, const std::string &where, Geometry &g)
    {
        int ip = attribute(p, "POSITION");
        if (ip < 0) fail(RADM_ERROR_MALFORMED, where + "/attributes", "no POSITION attribute");
        g.pos = read_floats(ip, TINYGLTF_TYPE_VEC3, Kind::position, where + "/attributes/POSITION");
        g.vertices = g.pos.size() / 3;
        /* counts first: a huge count is refused before anything is read */
        for (const char *name : {"NORMAL", "TEXCOORD_0", "TEXCOORD_1", "COLOR_0"}) {
            int i = attribute(p, name);
            if (i < 0) continue;
            const tinygltf::Accessor &a = accessor(i, where + "/attributes/" + name);
            if (a.count != g.vertices)
                fail(RADM_ERROR_INCONSISTENT, where + "/attributes/" + name, "%zu elements where POSITION has %zu",
                     a.count, g.vertices);
        }
        int in = attribute(p, "NORMAL");
        if (in >= 0) g.nrm = read_floats(in, TINYGLTF_TYPE_VEC3, Kind::normal, where + "/attributes/NORMAL");
        for (int s = 0; s < 2; s++) {
            std::string name = "TEXCOORD_" + std::to_string(s);
            int it = attribute(p, name.c_str());
            if (it >= 0) g.uv[s] = read_floats(it, TINYGLTF_TYPE_VEC2, Kind::texcoord, where + "/attributes/" + name);
        }
        int ic = attribute(p, "COLOR_0");
        if (ic >= 0) {
            const tinygltf::Accessor &a = accessor(ic, where + "/attributes/COLOR_0");
            if (a.type != TINYGLTF_TYPE_VEC3 && a.type != TINYGLTF_TYPE_VEC4)
                fail(RADM_ERROR_MALFORMED, where + "/attributes/COLOR_0", "must be VEC3 or VEC4");
            const int type = a.type;
            std::vector<float> c = read_floats(ic, type, Kind::color, where + "/attributes/COLOR_0");
            const size_t nc = type == TINYGLTF_TYPE_VEC4 ? 4 : 3;
            g.col.resize(c.size() / nc * 3);
            for (size_t i = 0; i < c.size() / nc; i++)
                for (size_t k = 0; k < 3; k++) g.col[i * 3 + k] = c[i * nc + k];
        }
        if (p.indices >= 0) {
            g.idx = read_indices(p.indices, g.vertices, where + "/indices");
            g.indexed = true;
        }
    }

    void read_draco(const tinygltf::Primitive &p, const tinygltf::Value &ext, const std::string &where,
                    size_t mesh_index, size_t prim_index, Geometry &g)
    {
        const std::string ew = where + "/extensions/KHR_draco_mesh_compression";
        if (!ext.IsObject() || !ext.Has("bufferView") || !ext.Get("bufferView").IsInt() || !ext.Has("attributes") ||
            !ext.Get("attributes").IsObject())
            fail(RADM_ERROR_MALFORMED, ew, "needs an integer bufferView and an attributes object");
        int bvi = ext.Get("bufferView").GetNumberAsInt();
        if (bvi < 0 || (size_t)bvi >= model.bufferViews.size())
            fail(RADM_ERROR_MALFORMED, ew + "/bufferView", "bufferView %d does not exist", bvi);
        const tinygltf::BufferView &bv = model.bufferViews[(size_t)bvi];
        if (bv.buffer < 0 || (size_t)bv.buffer >= model.buffers.size())
            fail(RADM_ERROR_MALFORMED, ptr("bufferViews", (size_t)bvi) + "/buffer", "buffer %d does not exist",
                 bv.buffer);
        const tinygltf::Buffer &b = model.buffers[(size_t)bv.buffer];
        if (bv.byteOffset > b.data.size() || bv.byteLength > b.data.size() - bv.byteOffset)
            fail(RADM_ERROR_TRUNCATED, ptr("bufferViews", (size_t)bvi), "lies past the end of buffer %d (%zu bytes)",
                 bv.buffer, b.data.size());
        draco::DecoderBuffer buf;
        buf.Init(reinterpret_cast<const char *>(b.data.data() + bv.byteOffset), bv.byteLength);
        draco::Decoder decoder;
        auto decoded = decoder.DecodeMeshFromBuffer(&buf);
        if (!decoded.ok()) fail(RADM_ERROR_MALFORMED, ew, "Draco cannot decode it: %s", decoded.status().error_msg());
        std::unique_ptr<draco::Mesh> dm = std::move(decoded).value();
        if (dm->num_points() > kMaxVertices || dm->num_faces() > kMaxTriangles)
            fail(RADM_ERROR_TOO_LARGE, ew, "%u points / %u faces is more than allowed", (unsigned)dm->num_points(),
                 (unsigned)dm->num_faces());
        g.vertices = dm->num_points();
        const tinygltf::Value &attrs = ext.Get("attributes");
        auto get = [&](const char *name, int nc, std::vector<float> &out, bool required) {
            if (!attrs.Has(name)) {
                if (required) fail(RADM_ERROR_MALFORMED, ew + "/attributes", "no %s attribute", name);
                return;
            }
            const tinygltf::Value &v = attrs.Get(name);
            if (!v.IsInt()) fail(RADM_ERROR_MALFORMED, ew + "/attributes/" + name, "not an integer id");
            const draco::PointAttribute *att = dm->GetAttributeByUniqueId((uint32_t)v.GetNumberAsInt());
            if (!att)
                fail(RADM_ERROR_MALFORMED, ew + "/attributes/" + name, "Draco data has no attribute with id %d",
                     v.GetNumberAsInt());
            if (att->num_components() < nc)
                fail(RADM_ERROR_MALFORMED, ew + "/attributes/" + name, "%d components where %d are needed",
                     (int)att->num_components(), nc);
            out.assign(g.vertices * (size_t)nc, 0.0f);
            for (uint32_t i = 0; i < g.vertices; i++) {
                draco::AttributeValueIndex avi = att->mapped_index(draco::PointIndex(i));
                if (!att->ConvertValue<float>(avi, (int8_t)nc, &out[(size_t)i * (size_t)nc]))
                    fail(RADM_ERROR_MALFORMED, ew + "/attributes/" + name, "value %u cannot be read", i);
            }
        };
        get("POSITION", 3, g.pos, true);
        get("NORMAL", 3, g.nrm, false);
        get("TEXCOORD_0", 2, g.uv[0], false);
        get("TEXCOORD_1", 2, g.uv[1], false);
        get("COLOR_0", 3, g.col, false);
        g.idx.resize((size_t)dm->num_faces() * 3);
        for (draco::FaceIndex f(0); f < dm->num_faces(); ++f) {
            const draco::Mesh::Face &face = dm->face(f);
            for (int k = 0; k < 3; k++) {
                uint32_t v = face[k].value();
                if (v >= g.vertices)
                    fail(RADM_ERROR_MALFORMED, ew, "face %u refers to point %u of %zu", f.value(), v, g.vertices);
                g.idx[(size_t)f.value() * 3 + (size_t)k] = v;
            }
        }
        g.indexed = true;
        (void)p;
        auto ia = draco_index_accessor.find({mesh_index, prim_index});
        if (ia != draco_index_accessor.end()) {
            const tinygltf::Accessor &a = accessor(ia->second, where + "/indices");
            if (a.count != g.idx.size())
                fail(RADM_ERROR_INCONSISTENT, where + "/indices",
                     "accessor %d says %zu indices, the Draco data has %zu", ia->second, a.count, g.idx.size());
        }
    }

    void add_primitive(size_t node_index, size_t mesh_index, size_t prim_index, const Mat4 &world)
    {
        if (++drawn > limits.primitives)
            fail(RADM_ERROR_TOO_LARGE, ptr("nodes", node_index) + "/mesh",
                 "the scene draws more than %u primitives (--max-primitives; docs/CLI.md, \"Limits on glTF input\")",
                 limits.primitives);
        const tinygltf::Primitive &p = model.meshes[mesh_index].primitives[prim_index];
        const std::string where = ptr("meshes", mesh_index) + "/primitives/" + std::to_string(prim_index);
        int mode = p.mode < 0 ? TINYGLTF_MODE_TRIANGLES : p.mode;
        if (mode != TINYGLTF_MODE_TRIANGLES) {
            skipped++;
            warn("%s: mode %d is not TRIANGLES (4); primitive skipped", where.c_str(), mode);
            return;
        }
        if (p.material >= 0 && (size_t)p.material >= model.materials.size())
            fail(RADM_ERROR_MALFORMED, where + "/material", "material %d does not exist", p.material);
        Geometry g;
        auto draco_it = p.extensions.find("KHR_draco_mesh_compression");
        if (draco_it != p.extensions.end())
            read_draco(p, draco_it->second, where, mesh_index, prim_index, g);
        else
            read_plain(p, where, g);
        for (size_t i = 0; i < g.pos.size(); i++)
            if (!std::isfinite(g.pos[i]))
                fail(RADM_ERROR_NOT_FINITE, where + "/attributes/POSITION", "vertex %zu has a non-finite coordinate",
                     i / 3);
        for (float &f : g.nrm)
            if (!std::isfinite(f)) f = 0.0f; // falls back to the geometric normal below
        for (int s = 0; s < 2; s++)
            for (size_t i = 0; i < g.uv[s].size(); i++)
                if (!std::isfinite(g.uv[s][i]))
                    fail(RADM_ERROR_NOT_FINITE, where + "/attributes/TEXCOORD_" + std::to_string(s),
                         "vertex %zu has a non-finite texture coordinate", i / 2);
        size_t clamped = 0;
        for (size_t i = 0; i < g.col.size(); i++) {
            if (!std::isfinite(g.col[i]))
                fail(RADM_ERROR_NOT_FINITE, where + "/attributes/COLOR_0", "vertex %zu has a non-finite colour", i / 3);
            if (g.col[i] < 0.0f || g.col[i] > 1.0f) {
                g.col[i] = std::min(std::max(g.col[i], 0.0f), 1.0f);
                clamped++;
            }
        }
        if (clamped)
            note("vertex colours clamped to [0, 1]", clamped,
                 where + "/attributes/COLOR_0: " + std::to_string(clamped) + " components outside [0, 1] clamped");
        size_t corners = g.indexed ? g.idx.size() : g.vertices;
        if (corners % 3 != 0)
            fail(RADM_ERROR_MALFORMED, where + (g.indexed ? "/indices" : "/attributes/POSITION"),
                 "%zu vertices do not make whole triangles", corners);
        if (pos.size() / 9 + corners / 3 > kMaxTriangles)
            fail(RADM_ERROR_TOO_LARGE, where, "the scene passes %llu triangles", (unsigned long long)kMaxTriangles);

        // Normals go through the inverse transpose of the upper 3x3 (its
        // cofactor matrix: the same up to the determinant's factor, which the
        // normalisation removes and whose sign is handled by det below).
        const double *m = world.m;
        double a[9] = {m[0], m[1], m[2], m[4], m[5], m[6], m[8], m[9], m[10]}; // columns
        double cof[9] = {a[4] * a[8] - a[5] * a[7], a[5] * a[6] - a[3] * a[8], a[3] * a[7] - a[4] * a[6],
                         a[2] * a[7] - a[1] * a[8], a[0] * a[8] - a[2] * a[6], a[1] * a[6] - a[0] * a[7],
                         a[1] * a[5] - a[2] * a[4], a[2] * a[3] - a[0] * a[5], a[0] * a[4] - a[1] * a[3]};
        double det = a[0] * cof[0] + a[3] * cof[3] + a[6] * cof[6];
        // A mirroring transform reverses the winding; swapping two corners
        // restores counter-clockwise front faces.
        bool flip = det < 0;
        double nsign = det < 0 ? -1.0 : 1.0;

        uint32_t material_index;
        if (p.material >= 0) {
            material_index = (uint32_t)p.material;
        } else {
            need_default_material = true;
            material_index = (uint32_t)model.materials.size();
        }
        size_t dropped = 0;
        for (int s = 0; s < 2; s++)
            if (!g.uv[s].empty() && !has_uv[s]) {
                has_uv[s] = true;
                uv[s].assign(pos.size() / 9 * 6, 0.0f);
            }
        if (!g.col.empty() && !has_col) {
            has_col = true;
            col.assign(pos.size() / 9 * 9, 1.0f);
        }
        for (size_t t = 0; t < corners / 3; t++) {
            uint32_t v[3];
            for (int k = 0; k < 3; k++) v[k] = g.indexed ? g.idx[t * 3 + (size_t)k] : (uint32_t)(t * 3 + (size_t)k);
            if (flip) std::swap(v[1], v[2]);
            double w[3][3];
            for (int k = 0; k < 3; k++) {
                const float *q = &g.pos[(size_t)v[k] * 3];
                for (int r = 0; r < 3; r++) w[k][r] = m[r] * q[0] + m[4 + r] * q[1] + m[8 + r] * q[2] + m[12 + r];
            }
            double e1[3], e2[3], gn[3];
            for (int r = 0; r < 3; r++) {
                e1[r] = w[1][r] - w[0][r];
                e2[r] = w[2][r] - w[0][r];
            }
            gn[0] = e1[1] * e2[2] - e1[2] * e2[1];
            gn[1] = e1[2] * e2[0] - e1[0] * e2[2];
            gn[2] = e1[0] * e2[1] - e1[1] * e2[0];
            double gl = std::sqrt(gn[0] * gn[0] + gn[1] * gn[1] + gn[2] * gn[2]);
            double scale = std::max({std::fabs(e1[0]), std::fabs(e1[1]), std::fabs(e1[2]), std::fabs(e2[0]),
                                     std::fabs(e2[1]), std::fabs(e2[2])});
            // Zero area relative to the triangle's own size (also catches
            // repeated indices): it has no normal and scatters no light.
            // Also under 1e-24 m^2 (1e-12 m edges) whatever its shape: a 1e-40
            // triangle reached the self-check as a patch of area 0.
            if (!(gl > 1e-12 * scale * scale) || !(gl > 2e-24) || !std::isfinite(gl)) {
                dropped++;
                continue;
            }
            for (int k = 0; k < 3; k++)
                for (int r = 0; r < 3; r++) {
                    if (!std::isfinite(w[k][r]))
                        fail(RADM_ERROR_NOT_FINITE, ptr("nodes", node_index), "the transformed vertex %u is not finite",
                             v[k]);
                    if (!(std::fabs(w[k][r]) <= kMaxCoordinate))
                        fail(RADM_ERROR_MALFORMED, ptr("nodes", node_index),
                             "the transformed vertex %u is %g m from the origin, beyond %g m", v[k], w[k][r],
                             kMaxCoordinate);
                    pos.push_back((float)w[k][r]);
                }
            for (int k = 0; k < 3; k++) {
                double n[3] = {gn[0] / gl, gn[1] / gl, gn[2] / gl};
                if (!g.nrm.empty()) {
                    const float *q = &g.nrm[(size_t)v[k] * 3];
                    double tn[3];
                    for (int r = 0; r < 3; r++) tn[r] = nsign * (cof[r] * q[0] + cof[3 + r] * q[1] + cof[6 + r] * q[2]);
                    double l = std::sqrt(tn[0] * tn[0] + tn[1] * tn[1] + tn[2] * tn[2]);
                    if (l > 0 && std::isfinite(l))
                        for (int r = 0; r < 3; r++) n[r] = tn[r] / l;
                }
                for (int r = 0; r < 3; r++) nrm.push_back((float)n[r]);
            }
            for (int s = 0; s < 2; s++) {
                if (!has_uv[s]) continue;
                for (int k = 0; k < 3; k++)
                    for (int c = 0; c < 2; c++)
                        uv[s].push_back(g.uv[s].empty() ? 0.0f : g.uv[s][(size_t)v[k] * 2 + (size_t)c]);
            }
            if (has_col)
                for (int k = 0; k < 3; k++)
                    for (int c = 0; c < 3; c++)
                        col.push_back(g.col.empty() ? 1.0f : g.col[(size_t)v[k] * 3 + (size_t)c]);
            mat.push_back(material_index);
            node.push_back((uint32_t)node_index);
            mesh.push_back((uint32_t)mesh_index);
            prim.push_back((uint32_t)prim_index);
        }
        degenerate += (uint32_t)dropped;
        if (dropped)
            note("degenerate triangles dropped", dropped,
                 where + ": " + std::to_string(dropped) + " degenerate triangle" + (dropped == 1 ? "" : "s") +
                     " dropped");
    }

    // ---- nodes -----------------------------------------------------------

    Mat4 local_matrix(size_t i)
    {
        const tinygltf::Node &n = model.nodes[i];
        const std::string where = ptr("nodes", i);
        auto finite = [&](const std::vector<double> &v, const char *what) {
            for (double d : v)
                if (!std::isfinite(d)) fail(RADM_ERROR_NOT_FINITE, where + "/" + what, "has a non-finite value");
        };
        Mat4 r = identity();
        if (!n.matrix.empty()) {
            if (n.matrix.size() != 16)
                fail(RADM_ERROR_MALFORMED, where + "/matrix", "has %zu numbers, not 16", n.matrix.size());
            finite(n.matrix, "matrix");
            for (int k = 0; k < 16; k++) r.m[k] = n.matrix[(size_t)k];
            return r;
        }
        if (!n.translation.empty() && n.translation.size() != 3)
            fail(RADM_ERROR_MALFORMED, where + "/translation", "has %zu numbers, not 3", n.translation.size());
        if (!n.rotation.empty() && n.rotation.size() != 4)
            fail(RADM_ERROR_MALFORMED, where + "/rotation", "has %zu numbers, not 4", n.rotation.size());
        if (!n.scale.empty() && n.scale.size() != 3)
            fail(RADM_ERROR_MALFORMED, where + "/scale", "has %zu numbers, not 3", n.scale.size());
        finite(n.translation, "translation");
        finite(n.rotation, "rotation");
        finite(n.scale, "scale");
        double t[3] = {0, 0, 0}, q[4] = {0, 0, 0, 1}, s[3] = {1, 1, 1};
        for (size_t k = 0; k < n.translation.size(); k++) t[k] = n.translation[k];
        for (size_t k = 0; k < n.scale.size(); k++) s[k] = n.scale[k];
        if (!n.rotation.empty()) {
            double l = 0;
            for (size_t k = 0; k < 4; k++) l += n.rotation[k] * n.rotation[k];
            l = std::sqrt(l);
            if (!(l > 1e-9)) fail(RADM_ERROR_MALFORMED, where + "/rotation", "is not a unit quaternion");
            for (size_t k = 0; k < 4; k++) q[k] = n.rotation[k] / l;
        }
        double x = q[0], y = q[1], z = q[2], w = q[3];
        double rot[9] = {1 - 2 * (y * y + z * z), 2 * (x * y + z * w),     2 * (x * z - y * w),
                         2 * (x * y - z * w),     1 - 2 * (x * x + z * z), 2 * (y * z + x * w),
                         2 * (x * z + y * w),     2 * (y * z - x * w),     1 - 2 * (x * x + y * y)};
        for (int c = 0; c < 3; c++)
            for (int row = 0; row < 3; row++) r.m[c * 4 + row] = rot[c * 3 + row] * s[c];
        r.m[12] = t[0];
        r.m[13] = t[1];
        r.m[14] = t[2];
        return r;
    }

    void check_graph()
    {
        size_t n = model.nodes.size();
        std::vector<int> parent(n, -1);
        for (size_t i = 0; i < n; i++)
            for (size_t c = 0; c < model.nodes[i].children.size(); c++) {
                int child = model.nodes[i].children[c];
                std::string where = ptr("nodes", i) + "/children/" + std::to_string(c);
                if (child < 0 || (size_t)child >= n) fail(RADM_ERROR_MALFORMED, where, "node %d does not exist", child);
                if ((size_t)child == i) fail(RADM_ERROR_MALFORMED, where, "node %zu is its own child (a cycle)", i);
                if (parent[(size_t)child] >= 0)
                    fail(RADM_ERROR_MALFORMED, where, "node %d already has parent %d: the node graph is not a tree",
                         child, parent[(size_t)child]);
                parent[(size_t)child] = (int)i;
            }
        // With one parent each, a cycle is a loop of parent links.
        std::vector<int> state(n, 0); // 0 unseen, 1 on the current walk, 2 done
        for (size_t i = 0; i < n; i++) {
            std::vector<size_t> walk;
            for (size_t j = i;;) {
                if (state[j] == 2) break;
                if (state[j] == 1)
                    fail(RADM_ERROR_MALFORMED, ptr("nodes", j) + "/children",
                         "the node graph has a cycle through node %zu", j);
                state[j] = 1;
                walk.push_back(j);
                if (parent[j] < 0) break;
                j = (size_t)parent[j];
            }
            for (size_t k : walk) state[k] = 2;
        }
    }

    void visit(size_t i, const Mat4 &parent_world, int depth)
    {
        if (depth > kMaxNodeDepth)
            fail(RADM_ERROR_TOO_LARGE, ptr("nodes", i), "the node tree is deeper than %d", kMaxNodeDepth);
        const tinygltf::Node &n = model.nodes[i];
        Mat4 world = mul(parent_world, local_matrix(i));
        if (n.mesh >= 0) {
            if ((size_t)n.mesh >= model.meshes.size())
                fail(RADM_ERROR_MALFORMED, ptr("nodes", i) + "/mesh", "mesh %d does not exist", n.mesh);
            for (size_t p = 0; p < model.meshes[(size_t)n.mesh].primitives.size(); p++)
                add_primitive(i, (size_t)n.mesh, p, world);
        }
        if (n.camera >= 0) {
            if ((size_t)n.camera >= model.cameras.size())
                fail(RADM_ERROR_MALFORMED, ptr("nodes", i) + "/camera", "camera %d does not exist", n.camera);
            add_camera((size_t)n.camera, i, world);
        }
        auto le = n.extensions.find("KHR_lights_punctual");
        if (le != n.extensions.end()) {
            const tinygltf::Value &v = le->second;
            std::string where = ptr("nodes", i) + "/extensions/KHR_lights_punctual/light";
            if (!v.IsObject() || !v.Has("light") || !v.Get("light").IsInt())
                fail(RADM_ERROR_MALFORMED, where, "needs an integer light index");
            int li = v.Get("light").GetNumberAsInt();
            if (li < 0 || (size_t)li >= model.lights.size())
                fail(RADM_ERROR_MALFORMED, where, "light %d does not exist", li);
            add_light((size_t)li, i, world);
        }
        for (int c : n.children) visit((size_t)c, world, depth + 1);
    }

    static void copy_name(char dst[64], const std::string &s) { snprintf(dst, 64, "%s", s.c_str()); }

    // A camera's or light's node: its world transform must stay within
    // kMaxCoordinate (translation) and keep float-sized axes.
    static void check_world(const Mat4 &world, size_t node, const char *what)
    {
        for (int k = 0; k < 16; k++)
            if (!(std::fabs(world.m[k]) <= (k >= 12 ? kMaxCoordinate : 1e12)))
                fail(RADM_ERROR_MALFORMED, ptr("nodes", node),
                     "the %s's world transform has %g at element %d, beyond %g", what, world.m[k], k, kMaxCoordinate);
    }

    // A positive size that stays a positive float (1e308 became inf).
    static void check_size(double v, const std::string &where, bool zero_ok)
    {
        if (!((zero_ok ? v >= 0 : v > 0) && v <= kMaxCoordinate))
            fail(RADM_ERROR_MALFORMED, where, "%g is not in %s0, %g]", v, zero_ok ? "[" : "(", kMaxCoordinate);
    }

    void add_camera(size_t ci, size_t ni, const Mat4 &world)
    {
        check_world(world, ni, "camera");
        const tinygltf::Camera &c = model.cameras[ci];
        radm_camera out{};
        std::string where = ptr("cameras", ci);
        if (c.type == "perspective") {
            out.perspective = 1;
            out.yfov = (float)c.perspective.yfov;
            out.aspect = (float)c.perspective.aspectRatio;
            out.znear = (float)c.perspective.znear;
            out.zfar = (float)c.perspective.zfar;
            if (!(out.yfov > 0 && out.yfov < 3.14159265f))
                fail(RADM_ERROR_MALFORMED, where + "/perspective/yfov", "%g is not in (0, pi)", (double)out.yfov);
            if (!(out.znear > 0)) fail(RADM_ERROR_MALFORMED, where + "/perspective/znear", "must be > 0");
            check_size(c.perspective.znear, where + "/perspective/znear", false);
            if (c.perspective.aspectRatio != 0.0)
                check_size(c.perspective.aspectRatio, where + "/perspective/aspectRatio", false);
            if (c.perspective.zfar != 0.0) check_size(c.perspective.zfar, where + "/perspective/zfar", false);
        } else if (c.type == "orthographic") {
            check_size(std::fabs(c.orthographic.xmag), where + "/orthographic/xmag", false);
            check_size(std::fabs(c.orthographic.ymag), where + "/orthographic/ymag", false);
            check_size(c.orthographic.znear, where + "/orthographic/znear", true);
            check_size(c.orthographic.zfar, where + "/orthographic/zfar", false);
            out.xmag = (float)c.orthographic.xmag;
            out.ymag = (float)c.orthographic.ymag;
            out.znear = (float)c.orthographic.znear;
            out.zfar = (float)c.orthographic.zfar;
        } else {
            fail(RADM_ERROR_MALFORMED, where + "/type", "\"%s\" is neither perspective nor orthographic",
                 c.type.c_str());
        }
        for (int k = 0; k < 16; k++) out.world[k] = (float)world.m[k];
        copy_name(out.name, c.name);
        cameras.push_back(out);
    }

    void add_light(size_t li, size_t ni, const Mat4 &world)
    {
        check_world(world, ni, "light");
        const tinygltf::Light &l = model.lights[li];
        std::string where = "/extensions/KHR_lights_punctual/lights/" + std::to_string(li);
        radm_light out{};
        if (l.type == "point")
            out.type = RADM_LIGHT_POINT;
        else if (l.type == "spot")
            out.type = RADM_LIGHT_SPOT;
        else if (l.type == "directional")
            out.type = RADM_LIGHT_DIRECTIONAL;
        else
            fail(RADM_ERROR_MALFORMED, where + "/type", "unknown light type \"%s\"", l.type.c_str());
        for (int c = 0; c < 3; c++) out.color[c] = l.color.size() >= 3 ? (float)l.color[(size_t)c] : 1.0f;
        out.intensity = (float)l.intensity;
        out.range = (float)l.range;
        out.inner_cone = (float)l.spot.innerConeAngle;
        out.outer_cone = (float)l.spot.outerConeAngle;
        for (int c = 0; c < 3; c++) out.position[c] = (float)world.m[12 + c];
        double d[3] = {-world.m[8], -world.m[9], -world.m[10]};
        double dl = std::sqrt(d[0] * d[0] + d[1] * d[1] + d[2] * d[2]);
        for (int c = 0; c < 3; c++) out.direction[c] = dl > 0 ? (float)(d[c] / dl) : (c == 2 ? -1.0f : 0.0f);
        bool ok = std::isfinite(out.intensity) && out.intensity >= 0 && std::isfinite(out.range) && out.range >= 0;
        for (int c = 0; c < 3; c++) ok = ok && std::isfinite(out.color[c]) && out.color[c] >= 0;
        if (!ok) fail(RADM_ERROR_MALFORMED, where, "color, intensity and range must be finite and >= 0");
        lights.push_back(out);
    }

    // ---- materials and textures -----------------------------------------

    static float srgb_to_linear(float c) { return c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f); }

    static radm_wrap wrap_mode(int mode)
    {
        switch (mode) {
        case TINYGLTF_TEXTURE_WRAP_CLAMP_TO_EDGE: return RADM_WRAP_CLAMP;
        case TINYGLTF_TEXTURE_WRAP_MIRRORED_REPEAT: return RADM_WRAP_MIRROR;
        default: return RADM_WRAP_REPEAT;
        }
    }

    static uint32_t be32(const unsigned char *p)
    {
        return (uint32_t)p[0] << 24 | (uint32_t)p[1] << 16 | (uint32_t)p[2] << 8 | (uint32_t)p[3];
    }

    static bool png_complete(const std::vector<unsigned char> &b, std::string &why)
    {
        size_t at = 8;
        bool first = true;
        while (b.size() - at >= 12) {
            uint32_t len = be32(&b[at]);
            if (len > b.size() - at - 12) {
                why = "PNG chunk at byte " + std::to_string(at) + " runs past the end of the image data";
                return false;
            }
            if (first && memcmp(&b[at + 4], "IHDR", 4) != 0) {
                why = "PNG does not start with IHDR";
                return false;
            }
            first = false;
            uint32_t crc = radm_crc32(0, &b[at + 4], (size_t)len + 4);
            if (crc != be32(&b[at + 8 + len])) {
                why = "PNG chunk at byte " + std::to_string(at) + " fails its CRC";
                return false;
            }
            if (memcmp(&b[at + 4], "IEND", 4) == 0) return true;
            at += 12 + (size_t)len;
        }
        why = "PNG ends before its IEND chunk (truncated)";
        return false;
    }

    static bool jpeg_complete(const std::vector<unsigned char> &b, std::string &why)
    {
        // EOI (FF D9) at the end, allowing a little trailing padding.
        size_t from = b.size() > 64 ? b.size() - 64 : 2;
        for (size_t i = b.size(); i-- > from + 1;)
            if (b[i - 1] == 0xFF && b[i] == 0xD9) return true;
        why = "JPEG ends without its EOI marker (truncated)";
        return false;
    }

    int decode_texture(int ti, const std::string &from, bool srgb)
    {
        if (ti < 0 || (size_t)ti >= model.textures.size())
            fail(RADM_ERROR_MALFORMED, from + "/index", "texture %d does not exist", ti);
        std::vector<int> &map = texture_map[srgb ? 1 : 0];
        if (map[(size_t)ti] >= 0) return map[(size_t)ti];
        const tinygltf::Texture &t = model.textures[(size_t)ti];
        std::string where = ptr("textures", (size_t)ti);
        if (t.source < 0) {
            warn("%s has no image source; the material's factor is used alone", where.c_str());
            return -1;
        }
        if ((size_t)t.source >= model.images.size())
            fail(RADM_ERROR_MALFORMED, where + "/source", "image %d does not exist", t.source);
        std::string iw = ptr("images", (size_t)t.source);
        const std::vector<unsigned char> &bytes =
            (size_t)t.source < encoded.size() ? encoded[(size_t)t.source] : std::vector<unsigned char>();
        const char *name = nullptr;
        if (bytes.size() >= 8 && memcmp(bytes.data(), "\x89PNG\r\n\x1a\n", 8) == 0)
            name = "image.png";
        else if (bytes.size() >= 3 && bytes[0] == 0xFF && bytes[1] == 0xD8 && bytes[2] == 0xFF)
            name = "image.jpg";
        const tinygltf::Image &img = model.images[(size_t)t.source];
        if (bytes.empty() && !img.uri.empty() && img.uri.compare(0, 5, "data:") != 0) {
            /* an external file tinygltf could not read: say which */
            std::string file = base + "/" + img.uri;
            FILE *f = fopen(file.c_str(), "rb");
            if (f) fclose(f);
            warn("%s: %s %s; the material's factor is used alone", iw.c_str(), file.c_str(),
                 f ? "could not be read" : "not found");
            return -1;
        }
        if (!name) {
            // KTX2, WebP and the like come with extensions this importer
            // does not decode: the material keeps its factor alone.
            warn("%s is not a PNG or JPEG image (%zu bytes); the material's factor is used alone", iw.c_str(),
                 bytes.size());
            return -1;
        }
        // OpenImageIO 2.4's PNG reader leaks (and libpng prints) when the
        // stream ends early or a chunk is damaged, so the chunk structure
        // and CRCs are checked here first; a JPEG must end with its EOI.
        std::string why;
        if (name[6] == 'p' ? !png_complete(bytes, why) : !jpeg_complete(bytes, why))
            fail(RADM_ERROR_MALFORMED, iw, "%s", why.c_str());
        OIIO::Filesystem::IOMemReader reader(const_cast<unsigned char *>(bytes.data()), bytes.size());
        auto in = OIIO::ImageInput::open(name, nullptr, &reader);
        if (!in) fail(RADM_ERROR_MALFORMED, iw, "OpenImageIO cannot open it: %s", OIIO::geterror().c_str());
        const OIIO::ImageSpec &spec = in->spec();
        if (spec.width <= 0 || spec.height <= 0 || spec.nchannels <= 0 ||
            (uint64_t)spec.width * (uint64_t)spec.height > limits.image_texels)
            fail(RADM_ERROR_TOO_LARGE, iw, "%dx%d image is empty or larger than %llu texels (--max-image-texels)",
                 spec.width, spec.height, (unsigned long long)limits.image_texels);
        decoded_texels += (uint64_t)spec.width * (uint64_t)spec.height;
        if (decoded_texels > limits.texels)
            fail(RADM_ERROR_TOO_LARGE, iw,
                 "decoding this %dx%d image would take the scene's textures past %llu texels (each texture is "
                 "decoded once per colour space; --max-texels)",
                 spec.width, spec.height, (unsigned long long)limits.texels);
        int nch = spec.nchannels;
        std::vector<float> px((size_t)spec.width * (size_t)spec.height * (size_t)nch);
        if (!in->read_image(0, 0, 0, nch, OIIO::TypeDesc::FLOAT, px.data()))
            fail(RADM_ERROR_MALFORMED, iw, "OpenImageIO cannot decode it: %s", in->geterror().c_str());
        in->close();
        radm_texture out{};
        out.width = (uint32_t)spec.width;
        out.height = (uint32_t)spec.height;
        size_t n = (size_t)out.width * out.height;
        out.rgb = (float *)malloc(n * 3 * sizeof(float));
        if (!out.rgb) throw std::bad_alloc();
        // Colour textures (baseColor, emissive) are sRGB-encoded in glTF, data
        // textures (metallicRoughness, transmission) linear; the alpha channel
        // (4 or 2 channels) is linear and kept for cut-outs.
        for (size_t i = 0; i < n; i++)
            for (int c = 0; c < 3; c++) {
                float v = std::min(std::max(px[i * (size_t)nch + (size_t)(nch >= 3 ? c : 0)], 0.0f), 1.0f);
                out.rgb[i * 3 + (size_t)c] = srgb ? srgb_to_linear(v) : v;
            }
        if (nch == 4 || nch == 2) {
            out.alpha = (float *)malloc(n * sizeof(float));
            if (!out.alpha) {
                free(out.rgb);
                throw std::bad_alloc();
            }
            for (size_t i = 0; i < n; i++)
                out.alpha[i] = std::min(std::max(px[i * (size_t)nch + (size_t)(nch - 1)], 0.0f), 1.0f);
        }
        out.wrap_s = out.wrap_t = RADM_WRAP_REPEAT;
        if (t.sampler >= 0) {
            if ((size_t)t.sampler >= model.samplers.size()) {
                free(out.rgb);
                free(out.alpha);
                fail(RADM_ERROR_MALFORMED, where + "/sampler", "sampler %d does not exist", t.sampler);
            }
            out.wrap_s = wrap_mode(model.samplers[(size_t)t.sampler].wrapS);
            out.wrap_t = wrap_mode(model.samplers[(size_t)t.sampler].wrapT);
        }
        textures.push_back(out);
        map[(size_t)ti] = (int)textures.size() - 1;
        return map[(size_t)ti];
    }

    static double number(const tinygltf::Value &v, double fallback)
    {
        return v.IsNumber() ? v.GetNumberAsDouble() : fallback;
    }

    radm_texture_ref texture_ref(const tinygltf::TextureInfo &info, const std::string &where, bool srgb = true)
    {
        radm_texture_ref r{};
        r.texture = -1;
        r.transform[0] = r.transform[3] = 1.0f;
        if (info.index < 0) return r;
        int texcoord = info.texCoord;
        auto tt = info.extensions.find("KHR_texture_transform");
        if (tt != info.extensions.end() && tt->second.IsObject()) {
            const tinygltf::Value &v = tt->second;
            double off[2] = {0, 0}, sc[2] = {1, 1}, rot = 0;
            if (v.Has("offset") && v.Get("offset").IsArray() && v.Get("offset").ArrayLen() == 2)
                for (int k = 0; k < 2; k++) off[k] = number(v.Get("offset").Get(k), 0);
            if (v.Has("scale") && v.Get("scale").IsArray() && v.Get("scale").ArrayLen() == 2)
                for (int k = 0; k < 2; k++) sc[k] = number(v.Get("scale").Get(k), 1);
            if (v.Has("rotation")) rot = number(v.Get("rotation"), 0);
            if (v.Has("texCoord") && v.Get("texCoord").IsInt()) texcoord = v.Get("texCoord").GetNumberAsInt();
            // T * R * S of the extension, as the 2x3 layout of radm_texture_ref.
            double c = std::cos(rot), s = std::sin(rot);
            double m[6] = {c * sc[0], -s * sc[0], s * sc[1], c * sc[1], off[0], off[1]};
            for (int k = 0; k < 6; k++) {
                if (!std::isfinite(m[k]))
                    fail(RADM_ERROR_NOT_FINITE, where + "/extensions/KHR_texture_transform", "is not finite");
                r.transform[k] = (float)m[k];
            }
        }
        if (texcoord < 0 || texcoord > 1) {
            warn("%s: texCoord %d is not supported (0 and 1 are); texture ignored", where.c_str(), texcoord);
            return r;
        }
        r.texcoord = (uint32_t)texcoord;
        if (opts && opts->skip_textures) {
            if ((size_t)info.index >= model.textures.size())
                fail(RADM_ERROR_MALFORMED, where + "/index", "texture %d does not exist", info.index);
            return r;
        }
        r.texture = decode_texture(info.index, where, srgb);
        return r;
    }

    // A textureInfo inside an extension (tinygltf parses only the core ones).
    tinygltf::TextureInfo texture_info(const tinygltf::Value &v, const std::string &where)
    {
        tinygltf::TextureInfo info;
        if (!v.IsObject() || !v.Has("index") || !v.Get("index").IsInt())
            fail(RADM_ERROR_MALFORMED, where + "/index", "a textureInfo needs an integer index");
        info.index = v.Get("index").GetNumberAsInt();
        if (v.Has("texCoord")) {
            if (!v.Get("texCoord").IsInt()) fail(RADM_ERROR_MALFORMED, where + "/texCoord", "not an integer");
            info.texCoord = v.Get("texCoord").GetNumberAsInt();
        }
        if (v.Has("extensions") && v.Get("extensions").IsObject()) {
            const tinygltf::Value &e = v.Get("extensions");
            if (e.Has("KHR_texture_transform"))
                info.extensions["KHR_texture_transform"] = e.Get("KHR_texture_transform");
        }
        return info;
    }

    // An image's size from its header, without decoding it (0 when unknown:
    // the decode then says what is wrong).
    uint64_t image_texels(int source) const
    {
        if (source < 0 || (size_t)source >= encoded.size()) return 0;
        const std::vector<unsigned char> &b = encoded[(size_t)source];
        if (b.size() >= 24 && memcmp(b.data(), "\x89PNG\r\n\x1a\n", 8) == 0) {
            auto be32 = [&](size_t at) {
                return (uint64_t)b[at] << 24 | (uint64_t)b[at + 1] << 16 | (uint64_t)b[at + 2] << 8 | b[at + 3];
            };
            return be32(16) * be32(20); /* IHDR: width, height */
        }
        if (b.size() >= 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF) {
            OIIO::Filesystem::IOMemReader reader(const_cast<unsigned char *>(b.data()), b.size());
            auto in = OIIO::ImageInput::open("image.jpg", nullptr, &reader);
            if (!in) return 0;
            const uint64_t n = (uint64_t)std::max(in->spec().width, 0) * (uint64_t)std::max(in->spec().height, 0);
            in->close();
            return n;
        }
        return 0;
    }

    // limits.texels over the textures the materials use, before any is
    // decoded (the decode's own count stays as the backstop).
    void check_texels()
    {
        if (opts && opts->skip_textures) return;
        std::set<std::pair<int, bool>> used; // texture, sRGB
        for (const tinygltf::Material &m : model.materials) {
            used.insert({m.pbrMetallicRoughness.baseColorTexture.index, true});
            used.insert({m.emissiveTexture.index, true});
            used.insert({m.pbrMetallicRoughness.metallicRoughnessTexture.index, false});
            auto tr = m.extensions.find("KHR_materials_transmission");
            if (tr != m.extensions.end() && tr->second.IsObject() && tr->second.Has("transmissionTexture")) {
                const tinygltf::Value &t = tr->second.Get("transmissionTexture");
                if (t.IsObject() && t.Has("index") && t.Get("index").IsInt())
                    used.insert({t.Get("index").Get<int>(), false});
            }
        }
        uint64_t total = 0;
        for (const auto &u : used) {
            if (u.first < 0 || (size_t)u.first >= model.textures.size()) continue;
            total += image_texels(model.textures[(size_t)u.first].source);
            if (total > limits.texels)
                fail(RADM_ERROR_TOO_LARGE, ptr("textures", (size_t)u.first),
                     "the materials' textures come to more than %llu texels (each texture decoded once per colour "
                     "space; --max-texels; docs/CLI.md, \"Limits on glTF input\")",
                     (unsigned long long)limits.texels);
        }
    }

    void read_materials()
    {
        check_texels();
        for (auto &m : texture_map) m.assign(model.textures.size(), -1);
        for (size_t i = 0; i < model.materials.size(); i++) {
            const tinygltf::Material &m = model.materials[i];
            std::string where = ptr("materials", i);
            radm_material out{};
            const std::vector<double> &bc = m.pbrMetallicRoughness.baseColorFactor;
            for (int c = 0; c < 3; c++) out.albedo[c] = bc.size() >= 3 ? (float)bc[(size_t)c] : 1.0f;
            out.alpha = bc.size() >= 4 ? (float)bc[3] : 1.0f;
            out.alpha_mode = m.alphaMode == "MASK"    ? RADM_ALPHA_MASK
                             : m.alphaMode == "BLEND" ? RADM_ALPHA_BLEND
                                                      : RADM_ALPHA_OPAQUE;
            out.alpha_cutoff = (float)m.alphaCutoff;
            if (!std::isfinite(out.alpha) || out.alpha < 0 || out.alpha > 1 || !std::isfinite(out.alpha_cutoff) ||
                out.alpha_cutoff < 0)
                fail(RADM_ERROR_MALFORMED, where, "baseColorFactor alpha must be in [0, 1] and alphaCutoff >= 0");
            double strength = 1.0;
            auto es = m.extensions.find("KHR_materials_emissive_strength");
            if (es != m.extensions.end() && es->second.IsObject() && es->second.Has("emissiveStrength"))
                strength = number(es->second.Get("emissiveStrength"), 1.0);
            for (int c = 0; c < 3; c++)
                out.emission[c] = m.emissiveFactor.size() >= 3 ? (float)(m.emissiveFactor[(size_t)c] * strength) : 0.0f;
            for (int c = 0; c < 3; c++)
                if (!std::isfinite(out.albedo[c]) || out.albedo[c] < 0 || out.albedo[c] > 1 ||
                    !std::isfinite(out.emission[c]) || out.emission[c] < 0)
                    fail(RADM_ERROR_MALFORMED, where, "baseColorFactor must be in [0, 1] and emission finite and >= 0");
            out.albedo_texture =
                texture_ref(m.pbrMetallicRoughness.baseColorTexture, where + "/pbrMetallicRoughness/baseColorTexture");
            out.emission_texture = texture_ref(m.emissiveTexture, where + "/emissiveTexture");
            // glTF's diffuse lobe: baseColor x (1 - metallic) x (1 - transmission)
            out.metallic = (float)m.pbrMetallicRoughness.metallicFactor;
            if (!std::isfinite(out.metallic) || out.metallic < 0 || out.metallic > 1)
                fail(RADM_ERROR_MALFORMED, where + "/pbrMetallicRoughness/metallicFactor", "must be in [0, 1]");
            out.metallic_texture = texture_ref(m.pbrMetallicRoughness.metallicRoughnessTexture,
                                               where + "/pbrMetallicRoughness/metallicRoughnessTexture", false);
            out.transmission_texture = texture_ref(tinygltf::TextureInfo(), where);
            auto tr = m.extensions.find("KHR_materials_transmission");
            if (tr != m.extensions.end() && tr->second.IsObject()) {
                const std::string tw = where + "/extensions/KHR_materials_transmission";
                const tinygltf::Value &v = tr->second;
                double f = v.Has("transmissionFactor") ? number(v.Get("transmissionFactor"), -1.0) : 0.0;
                if (!std::isfinite(f) || f < 0 || f > 1)
                    fail(RADM_ERROR_MALFORMED, tw + "/transmissionFactor", "must be a number in [0, 1]");
                out.transmission = (float)f;
                if (v.Has("transmissionTexture"))
                    out.transmission_texture =
                        texture_ref(texture_info(v.Get("transmissionTexture"), tw + "/transmissionTexture"),
                                    tw + "/transmissionTexture", false);
            }
            out.double_sided = m.doubleSided ? 1 : 0;
            copy_name(out.name, m.name);
            materials.push_back(out);
        }
    }

    // ---- whole file ------------------------------------------------------

    static bool keep_image(tinygltf::Image *, const int index, std::string *, std::string *, int, int,
                           const unsigned char *bytes, int size, void *user)
    {
        Loader *self = static_cast<Loader *>(user);
        if (index < 0) return false;
        if (self->encoded.size() <= (size_t)index) self->encoded.resize((size_t)index + 1);
        if (bytes && size > 0) self->encoded[(size_t)index].assign(bytes, bytes + size);
        return true;
    }

    // Before tinygltf reads any data: a file that needs an extension this
    // importer lacks is named as such (a meshopt file failed inside tinygltf
    // on its fallback buffer first).
    static void check_required(const nlohmann::ordered_json &j)
    {
        static const char *const supported[] = {
            "KHR_draco_mesh_compression", "KHR_texture_transform",  "KHR_materials_emissive_strength",
            "KHR_materials_transmission", "KHR_lights_punctual",    "KHR_mesh_quantization",
            "EXT_meshopt_compression",    "KHR_meshopt_compression"};
        if (!j.contains("extensionsRequired")) return;
        const nlohmann::ordered_json &r = j["extensionsRequired"]; // an array of strings: check_schema
        for (size_t i = 0; i < r.size(); i++) {
            const std::string name = r[i].get<std::string>();
            if (std::find(std::begin(supported), std::end(supported), name) == std::end(supported))
                fail(RADM_ERROR_UNSUPPORTED, ptr("extensionsRequired", i), "required extension %.100s is not supported",
                     name.c_str());
        }
    }

    static std::string one_line(std::string s)
    {
        for (char &c : s)
            if (c == '\n' || c == '\r') c = ' ';
        while (!s.empty() && s.back() == ' ') s.pop_back();
        return s;
    }

    void load()
    {
        radm_gltf_get_limits(&limits);
        radm_gltf::Document doc;
        radm_gltf::read_document(path, doc);
        radm_gltf::check_schema(doc.json, [](const std::string &w, const std::string &m) {
            fail(RADM_ERROR_MALFORMED, w, "%s", m.c_str());
        });
        // tinygltf 2.7 cannot decode Draco and refuses a primitive whose
        // indices accessor has no bufferView, which is how Draco primitives
        // are written; the indices come from the Draco data, so tinygltf
        // never sees them. The accessor count is checked against the faces.
        nlohmann::ordered_json &j = doc.json;
        check_required(j);
        radm_gltf::MeshoptViews meshopt;
        radm_gltf::meshopt_prepare(j, doc.binary, meshopt);
        if (j.contains("meshes"))
            for (size_t mi = 0; mi < j["meshes"].size(); mi++) {
                nlohmann::ordered_json &ps = j["meshes"][mi]["primitives"];
                for (size_t pi = 0; pi < ps.size(); pi++) {
                    nlohmann::ordered_json &p = ps[pi];
                    if (p.contains("extensions") && p["extensions"].contains("KHR_draco_mesh_compression") &&
                        p.contains("indices")) {
                        draco_index_accessor[{mi, pi}] = p["indices"].get<int>();
                        p.erase("indices");
                    }
                }
            }
        base = path;
        size_t slash = base.find_last_of('/');
        base = slash == std::string::npos ? std::string(".") : base.substr(0, slash);
        radm_gltf::check_file_uris(j, base);
        // before tinygltf copies them all
        if (j.contains("nodes") && j["nodes"].is_array() && j["nodes"].size() > limits.nodes)
            fail(RADM_ERROR_TOO_LARGE, "/nodes",
                 "%zu nodes, more than %u (--max-nodes; docs/CLI.md, \"Limits on glTF input\")", j["nodes"].size(),
                 limits.nodes);
        tinygltf::TinyGLTF gltf;
        gltf.SetImageLoader(keep_image, this);
        std::string error, warning;
        std::string text = j.dump();
        bool ok;
        if (doc.binary) {
            std::vector<unsigned char> glb = radm_gltf::glb_bytes(text, doc.has_bin ? &doc.bin : nullptr);
            ok = gltf.LoadBinaryFromMemory(&model, &error, &warning, glb.data(), (unsigned)glb.size(), base);
        } else {
            ok = gltf.LoadASCIIFromString(&model, &error, &warning, text.c_str(), (unsigned)text.size(), base);
        }
        if (!ok || !error.empty()) {
            std::string msg = one_line(error.empty() ? warning : error);
            if (msg.empty()) msg = "tinygltf cannot parse it";
            fail(RADM_ERROR_MALFORMED, "", "%s", msg.c_str());
        }
        for (size_t i = 0; i < model.buffers.size(); i++)
            if (model.buffers[i].data.empty()) fail(RADM_ERROR_IO, ptr("buffers", i), "buffer data is missing");
        radm_gltf::meshopt_decode(j, model, meshopt, kMaxVertices, kMaxTriangles, kMaxDecodedBytes);
        read_materials();
        check_graph();
        std::vector<int> roots;
        if (!model.scenes.empty()) {
            int si = model.defaultScene >= 0 ? model.defaultScene : 0;
            if ((size_t)si >= model.scenes.size()) fail(RADM_ERROR_MALFORMED, "/scene", "scene %d does not exist", si);
            roots = model.scenes[(size_t)si].nodes;
            std::string where = ptr("scenes", (size_t)si) + "/nodes";
            std::vector<char> seen(model.nodes.size(), 0);
            for (int r : roots) {
                if (r < 0 || (size_t)r >= model.nodes.size())
                    fail(RADM_ERROR_MALFORMED, where, "node %d does not exist", r);
                if (seen[(size_t)r]++) fail(RADM_ERROR_MALFORMED, where, "node %d is listed twice", r);
            }
        } else if (!model.nodes.empty()) {
            warn("no scene: every root node is used");
            std::vector<char> child(model.nodes.size(), 0);
            for (const tinygltf::Node &n : model.nodes)
                for (int c : n.children) child[(size_t)c] = 1;
            for (size_t i = 0; i < model.nodes.size(); i++)
                if (!child[i]) roots.push_back((int)i);
        }
        for (int r : roots) visit((size_t)r, identity(), 0);
    }

    template <class T> static T *copy_out(const std::vector<T> &v)
    {
        if (v.empty()) return nullptr;
        T *p = (T *)malloc(v.size() * sizeof(T));
        if (!p) throw std::bad_alloc();
        memcpy(p, v.data(), v.size() * sizeof(T));
        return p;
    }

    // What of the scene's materials a user should hear about: primitives
    // with no material (glTF's default material is a rough metal: no
    // diffuse light at all), and materials whose diffuse albedo passes 0.95
    // somewhere (the bounces then barely fade: a slow, stiff bake).
    void warn_materials(const radm_scene *s)
    {
        std::vector<std::set<std::pair<uint32_t, uint32_t>>> prims(s->material_count);
        for (uint32_t t = 0; t < s->triangle_count; t++) prims[s->material[t]].insert({s->mesh[t], s->primitive[t]});
        std::vector<float> mx((size_t)s->material_count * 3 + 1, 0.0f);
        radm_scene_albedo_max(s, mx.data());
        for (uint32_t m = 0; m < s->material_count; m++) {
            if (prims[m].empty()) continue;
            const size_t np = prims[m].size();
            if (need_default_material && m + 1 == s->material_count) {
                warn(
                    "%zu primitive%s no material: glTF's default material is a rough metal (metallic 1), whose "
                    "diffuse albedo is 0, so %s no light in the bake",
                    np, np == 1 ? " has" : "s have", np == 1 ? "it reflects" : "they reflect");
                continue;
            }
            const float a = std::max({mx[3 * m], mx[3 * m + 1], mx[3 * m + 2]});
            if (a > 0.95f)
                warn(
                    "%s \"%s\" (%zu primitive%s): diffuse albedo up to %.3f: above 0.95 the light barely fades "
                    "between bounces (slow to converge, and no real material reflects that much)",
                    ptr("materials", m).c_str(), s->materials[m].name, np, np == 1 ? "" : "s", a);
        }
    }

    radm_scene *result()
    {
        if (need_default_material) {
            // glTF's default material: baseColor 1, metallic 1, roughness 1
            // (a rough metal: no diffuse light at all)
            radm_material d{};
            d.albedo[0] = d.albedo[1] = d.albedo[2] = 1.0f;
            d.metallic = 1.0f;
            radm_texture_ref *refs[4] = {&d.albedo_texture, &d.emission_texture, &d.metallic_texture,
                                         &d.transmission_texture};
            for (radm_texture_ref *r : refs) {
                r->texture = -1;
                r->transform[0] = r->transform[3] = 1.0f;
            }
            d.alpha = 1.0f;
            d.alpha_cutoff = 0.5f;
            snprintf(d.name, sizeof d.name, "default");
            materials.push_back(d);
        }
        radm_scene *s = (radm_scene *)calloc(1, sizeof *s);
        if (!s) throw std::bad_alloc();
        try {
            s->triangle_count = (uint32_t)mat.size();
            s->positions = copy_out(pos);
            s->normals = copy_out(nrm);
            for (int k = 0; k < 2; k++) s->uv[k] = has_uv[k] ? copy_out(uv[k]) : nullptr;
            s->colors = has_col ? copy_out(col) : nullptr;
            s->material = copy_out(mat);
            s->node = copy_out(node);
            s->mesh = copy_out(mesh);
            s->primitive = copy_out(prim);
            s->material_count = (uint32_t)materials.size();
            s->materials = copy_out(materials);
            s->light_count = (uint32_t)lights.size();
            s->lights = copy_out(lights);
            s->camera_count = (uint32_t)cameras.size();
            s->cameras = copy_out(cameras);
            s->texture_count = (uint32_t)textures.size();
            s->textures = copy_out(textures);
        } catch (...) {
            radm_scene_free(s);
            throw;
        }
        textures.clear(); // the scene owns the pixels now
        warn_materials(s);
        for (int c = 0; c < 3; c++) s->bounds_min[c] = s->bounds_max[c] = 0.0f;
        for (size_t i = 0; i < pos.size(); i++) {
            int c = (int)(i % 3);
            if (i < 3 || pos[i] < s->bounds_min[c]) s->bounds_min[c] = pos[i];
            if (i < 3 || pos[i] > s->bounds_max[c]) s->bounds_max[c] = pos[i];
        }
        s->warning_count = warnings;
        s->degenerate_count = degenerate;
        s->skipped_primitive_count = skipped;
        return s;
    }
};

} // namespace

extern "C" radm_result radm_scene_load(const char *path, const radm_scene_load_options *opts, radm_scene **out,
                                       radm_error *err)
{
    if (out) *out = nullptr;
    if (!path || !out)
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, path ? path : "", "", UINT64_MAX,
                              "radm_scene_load needs a path and an output pointer");
    try {
        Loader loader;
        loader.path = path;
        loader.opts = opts;
        try {
            loader.load();
            *out = loader.result();
        } catch (...) {
            loader.flush_warnings();
            throw;
        }
        loader.flush_warnings();
        return RADM_OK;
    } catch (const Failure &f) {
        // A JSON pointer too long for radm_error.where goes whole into the message.
        if (f.where.size() >= sizeof err->where)
            return radm_error_set(err, f.code, path, "", UINT64_MAX, "%s: %s", f.where.c_str(), f.message.c_str());
        return radm_error_set(err, f.code, path, f.where.c_str(), UINT64_MAX, "%s", f.message.c_str());
    } catch (const std::bad_alloc &) {
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, path, "", UINT64_MAX, "out of memory");
    } catch (const std::exception &e) {
        return radm_error_set(err, RADM_ERROR_MALFORMED, path, "", UINT64_MAX, "%s", e.what());
    } catch (...) {
        return radm_error_set(err, RADM_ERROR_MALFORMED, path, "", UINT64_MAX, "unknown failure");
    }
}
