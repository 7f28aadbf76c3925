// EXT_meshopt_compression and KHR_meshopt_compression around tinygltf
// (meshopt_views.hpp); the codec's rules and the decoding are C
// (meshopt_decode.c).
#include "meshopt_views.hpp"

#include "gltf_json.hpp"
#include "meshopt_decode.h"

#include <string>
#include <utility>
#include <vector>

namespace radm_gltf
{

namespace
{

using json = nlohmann::ordered_json;

const char *const kNames[2] = {"EXT_meshopt_compression", "KHR_meshopt_compression"};

// The extension of o's "extensions" object that is one of kNames, or "".
std::string which(const json &o)
{
    if (!o.is_object() || !o.contains("extensions") || !o["extensions"].is_object()) return "";
    for (const char *k : kNames)
        if (o["extensions"].contains(k) && o["extensions"][k].is_object()) return k;
    return "";
}

// The schema checked these (gltf_json.cpp: integers up to 9e15, indices).
uint64_t get(const json &o, const char *k, uint64_t fallback)
{
    return o.contains(k) && o[k].is_number() ? (uint64_t)o[k].get<double>() : fallback;
}

bool flagged_fallback(const json &b)
{
    const std::string k = which(b);
    if (k.empty()) return false;
    const json &e = b["extensions"][k];
    return e.contains("fallback") && e["fallback"].is_boolean() && e["fallback"].get<bool>();
}

} // namespace

void meshopt_prepare(json &j, bool binary, MeshoptViews &m)
{
    m.ext.clear();
    if (!j.contains("bufferViews") || !j["bufferViews"].is_array()) return;
    const json &views = j["bufferViews"];
    for (const json &v : views) m.ext.push_back(which(v));
    const size_t nb = j.contains("buffers") && j["buffers"].is_array() ? j["buffers"].size() : 0;
    std::vector<char> plain(nb, 0), compressed(nb, 0), placeholder(nb, 0);
    for (size_t i = 0; i < views.size(); i++) {
        const uint64_t b = get(views[i], "buffer", UINT64_MAX);
        if (b < nb) (m.ext[i].empty() ? plain : compressed)[b] = 1;
    }
    // A fallback: tagged so, or (the extension's other form) a buffer with
    // no data of its own that only compressed bufferViews use.
    for (size_t b = 0; b < nb; b++) {
        const json &buf = j["buffers"][b];
        const bool glb_bin = binary && b == 0 && !buf.contains("uri");
        placeholder[b] = flagged_fallback(buf) || (!buf.contains("uri") && !glb_bin && compressed[b] && !plain[b]);
    }
    for (size_t i = 0; i < views.size(); i++) {
        const std::string w = "/bufferViews/" + std::to_string(i);
        const uint64_t b = get(views[i], "buffer", UINT64_MAX);
        if (m.ext[i].empty()) {
            if (b < nb && placeholder[b])
                fail(RADM_ERROR_MALFORMED, w + "/buffer",
                     "buffer %llu is a meshopt fallback buffer (no data of its own): only a bufferView with "
                     "EXT_meshopt_compression may use it",
                     (unsigned long long)b);
            continue;
        }
        const std::string ew = w + "/extensions/" + m.ext[i];
        const uint64_t src = get(views[i]["extensions"][m.ext[i]], "buffer", UINT64_MAX);
        if (src >= nb)
            fail(RADM_ERROR_MALFORMED, ew + "/buffer", "buffer %llu does not exist", (unsigned long long)src);
        if (placeholder[src])
            fail(RADM_ERROR_MALFORMED, ew + "/buffer",
                 "buffer %llu is a fallback buffer: the compressed data must lie in another", (unsigned long long)src);
    }
    if (j.contains("images") && j["images"].is_array())
        for (size_t i = 0; i < j["images"].size(); i++) {
            const uint64_t v = get(j["images"][i], "bufferView", UINT64_MAX);
            if (v < views.size() && !m.ext[v].empty())
                fail(RADM_ERROR_UNSUPPORTED, "/images/" + std::to_string(i) + "/bufferView",
                     "bufferView %llu is compressed with %s: compressed images are not supported",
                     (unsigned long long)v, m.ext[v].c_str());
        }
    // tinygltf reads a buffer without a uri in a .gltf as an error and, in
    // a .glb, as the BIN chunk (failing when byteLength is past it); a
    // fallback file is not read at all.
    for (size_t b = 0; b < nb; b++)
        if (placeholder[b])
            j["buffers"][b] = json::object({{"byteLength", 1}, {"uri", "data:application/octet-stream;base64,AA=="}});
}

void meshopt_decode(const json &j, tinygltf::Model &model, const MeshoptViews &m, uint64_t max_vertices,
                    uint64_t max_triangles, uint64_t max_bytes)
{
    uint64_t total = 0;
    for (size_t i = 0; i < m.ext.size() && i < model.bufferViews.size(); i++) {
        if (m.ext[i].empty()) continue;
        const json &v = j["bufferViews"][i];
        const json &e = v["extensions"][m.ext[i]];
        const std::string w = "/bufferViews/" + std::to_string(i), ew = w + "/extensions/" + m.ext[i];
        radm_meshopt_mode mode;
        radm_meshopt_filter filter = RADM_MESHOPT_FILTER_NONE;
        const std::string ms = e["mode"].get<std::string>();
        if (!radm_meshopt_mode_parse(ms.c_str(), &mode))
            fail(RADM_ERROR_MALFORMED, ew + "/mode", "\"%.40s\" is not ATTRIBUTES, TRIANGLES or INDICES", ms.c_str());
        const std::string fs = e.contains("filter") ? e["filter"].get<std::string>() : "NONE";
        if (!radm_meshopt_filter_parse(fs.c_str(), &filter) ||
            (filter == RADM_MESHOPT_FILTER_COLOR && m.ext[i] == kNames[0]))
            fail(RADM_ERROR_MALFORMED, ew + "/filter", "\"%.40s\" is not NONE, OCTAHEDRAL, QUATERNION or EXPONENTIAL",
                 fs.c_str());
        const uint64_t count = get(e, "count", 0), stride = get(e, "byteStride", 0);
        const uint64_t offset = get(e, "byteOffset", 0), size = get(e, "byteLength", 0);
        const uint64_t most = mode == RADM_MESHOPT_ATTRIBUTES ? max_vertices : 3 * max_triangles;
        if (count > most)
            fail(RADM_ERROR_TOO_LARGE, ew + "/count", "%llu elements, more than the %llu allowed",
                 (unsigned long long)count, (unsigned long long)most);
        radm_meshopt_problem p;
        if (radm_meshopt_check(mode, filter, count, stride, size, &p) != 0)
            fail(p.code, p.property[0] ? ew + "/" + p.property : ew, "%s", p.message);
        const uint64_t bytes = count * stride; // both bounded above: no overflow
        if (v.contains("byteStride") && get(v, "byteStride", 0) != stride)
            fail(RADM_ERROR_INCONSISTENT, w + "/byteStride", "%llu where the extension's byteStride is %llu",
                 (unsigned long long)get(v, "byteStride", 0), (unsigned long long)stride);
        if (get(v, "byteLength", 0) != bytes)
            fail(RADM_ERROR_INCONSISTENT, w + "/byteLength", "%llu where the extension's count x byteStride is %llu",
                 (unsigned long long)get(v, "byteLength", 0), (unsigned long long)bytes);
        total += bytes;
        if (total > max_bytes)
            fail(RADM_ERROR_TOO_LARGE, ew, "the compressed bufferViews decode to more than %llu bytes",
                 (unsigned long long)max_bytes);
        const uint64_t src = get(e, "buffer", 0); // checked by meshopt_prepare
        const std::vector<unsigned char> &data = model.buffers[src].data;
        if (offset > data.size() || size > data.size() - offset)
            fail(RADM_ERROR_TRUNCATED, ew, "bytes %llu to %llu lie past the end of buffer %llu (%zu bytes)",
                 (unsigned long long)offset, (unsigned long long)(offset + size), (unsigned long long)src, data.size());
        tinygltf::Buffer out;
        out.data.resize(bytes);
        if (radm_meshopt_decode(out.data.data(), mode, filter, count, stride, data.data() + offset, size, &p) != 0)
            fail(p.code, p.property[0] ? ew + "/" + p.property : ew, "%s", p.message);
        model.buffers.push_back(std::move(out));
        tinygltf::BufferView &bv = model.bufferViews[i];
        bv.buffer = (int)model.buffers.size() - 1;
        bv.byteOffset = 0;
        bv.byteLength = bytes;
    }
}

} // namespace radm_gltf
