// The JSON side of the glTF shim (nlohmann): reading .gltf/.glb, the core
// schema's type rules, the RADM_radiosity_transfer extension, and writing the
// baked glTF. Every extern "C" entry point catches all exceptions.
#include "gltf_json.hpp"

#include "radm/container.h"
#include "radm_gltf_limits.h"
#include "radm_gltf_write.h"
#include "radm_sha256.h"

#include <cerrno>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <sys/stat.h>
#include <unistd.h>
#include <filesystem>
#include <fstream>
#include <new>


namespace fs = std::filesystem;
using json = nlohmann::ordered_json;

namespace radm_gltf
{

static const char kExt[] = "RADM_radiosity_transfer";
// A glTF's JSON is a few MB at most; binaries beyond this are refused
// before they are read into memory.
static const uint64_t kMaxFileBytes = 1ull << 31;

void fail(radm_result code, const std::string &where, const char *fmt, ...)
{
    char buf[256];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    throw Failure{code, where, buf};
}

static uint32_t le32(const unsigned char *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

static std::vector<unsigned char> read_file(const char *path)
{
    FILE *f = fopen(path, "rb");
    if (!f) fail(RADM_ERROR_IO, "", "cannot open: %s", strerror(errno));
    std::vector<unsigned char> data;
    unsigned char buf[65536];
    size_t n;
    while ((n = fread(buf, 1, sizeof buf, f)) > 0) {
        if (data.size() + n > kMaxFileBytes) {
            fclose(f);
            fail(RADM_ERROR_TOO_LARGE, "", "larger than %llu bytes", (unsigned long long)kMaxFileBytes);
        }
        data.insert(data.end(), buf, buf + n);
    }
    bool bad = ferror(f) != 0;
    fclose(f);
    if (bad) fail(RADM_ERROR_IO, "", "read failed");
    return data;
}

// The JSON library builds, copies and frees a document recursively: 10^5
// nested arrays (200 KB) overflowed the stack. Nesting is counted before
// parsing (brackets outside strings); glTF itself nests about 8 deep.
static void check_depth(const unsigned char *p, size_t n)
{
    radm_gltf_limits limits;
    radm_gltf_get_limits(&limits);
    const size_t max_depth = limits.json_depth;
    size_t depth = 0;
    bool in_string = false;
    for (size_t i = 0; i < n; i++) {
        const unsigned char c = p[i];
        if (in_string) {
            if (c == '\\')
                i++;
            else if (c == '"')
                in_string = false;
        } else if (c == '"') {
            in_string = true;
        } else if (c == '[' || c == '{') {
            if (++depth > max_depth)
                fail(RADM_ERROR_TOO_LARGE, "JSON byte " + std::to_string(i),
                     "nested deeper than %zu (--max-json-depth; docs/CLI.md, \"Limits on glTF input\")", max_depth);
        } else if ((c == ']' || c == '}') && depth > 0) {
            depth--;
        }
    }
}

void read_document(const char *path, Document &doc)
{
    std::vector<unsigned char> data = read_file(path);
    const unsigned char *json_begin = data.data();
    size_t json_size = data.size();
    doc.binary = data.size() >= 4 && memcmp(data.data(), "glTF", 4) == 0;
    if (doc.binary) {
        // GLB: 12-byte header, then chunks (length, type, data), JSON first.
        if (data.size() < 20) fail(RADM_ERROR_TRUNCATED, "GLB header", "%zu bytes is too short", data.size());
        uint32_t version = le32(&data[4]), length = le32(&data[8]);
        if (version != 2) fail(RADM_ERROR_UNSUPPORTED_VERSION, "GLB header", "version %u, not 2", version);
        if (length > data.size())
            fail(RADM_ERROR_TRUNCATED, "GLB header", "says %u bytes, file has %zu", length, data.size());
        if (length < 20)
            fail(RADM_ERROR_MALFORMED, "GLB header", "says %u bytes, less than a header and a chunk", length);
        size_t at = 12;
        bool have_json = false;
        while (length - at >= 8) {
            uint32_t clen = le32(&data[at]), ctype = le32(&data[at + 4]);
            if (clen > length - at - 8)
                fail(RADM_ERROR_TRUNCATED, "GLB chunk at byte " + std::to_string(at),
                     "chunk of %u bytes runs past the end (%u bytes)", clen, length);
            const unsigned char *c = &data[at + 8];
            if (!have_json) {
                if (ctype != 0x4E4F534Au) fail(RADM_ERROR_MALFORMED, "GLB chunk 0", "first chunk is not JSON");
                json_begin = c;
                json_size = clen;
                have_json = true;
            } else if (ctype == 0x004E4942u && !doc.has_bin) {
                doc.has_bin = true;
                doc.bin.assign(c, c + clen);
            }
            at += 8 + (size_t)clen;
        }
        if (!have_json) fail(RADM_ERROR_MALFORMED, "GLB", "has no JSON chunk");
    }
    check_depth(json_begin, json_size);
    try {
        doc.json = json::parse(json_begin, json_begin + json_size);
    } catch (const json::parse_error &e) {
        std::string m = e.what();
        size_t p = m.find("parse error");
        fail(RADM_ERROR_MALFORMED, "JSON byte " + std::to_string(e.byte), "%s",
             (p == std::string::npos ? m : m.substr(p)).c_str());
    }
    if (!doc.json.is_object()) fail(RADM_ERROR_MALFORMED, "/", "the JSON root is not an object");
    // A GLB's buffer 0 without a uri is the BIN chunk: it must hold byteLength.
    const json &bufs = doc.json.contains("buffers") ? doc.json["buffers"] : json();
    if (doc.binary && bufs.is_array() && !bufs.empty() && bufs[0].is_object() && !bufs[0].contains("uri") &&
        bufs[0].contains("byteLength") && bufs[0]["byteLength"].is_number() &&
        bufs[0]["byteLength"].get<double>() > (double)doc.bin.size())
        fail(RADM_ERROR_TRUNCATED, "/buffers/0/byteLength", "says %.0f bytes but the GLB's BIN chunk has %zu",
             bufs[0]["byteLength"].get<double>(), doc.bin.size());
}

std::vector<unsigned char> glb_bytes(const std::string &text, const std::vector<unsigned char> *bin)
{
    size_t jlen = (text.size() + 3) & ~(size_t)3;
    size_t blen = bin ? (bin->size() + 3) & ~(size_t)3 : 0;
    size_t total = 12 + 8 + jlen + (bin ? 8 + blen : 0);
    if (total > 0xFFFFFFFFu) fail(RADM_ERROR_TOO_LARGE, "GLB", "output would pass 4 GiB");
    // JSON padding is spaces, BIN padding zeros.
    std::vector<unsigned char> out(total, 0);
    auto put = [&](size_t at, uint32_t x) {
        for (int i = 0; i < 4; i++) out[at + (size_t)i] = (unsigned char)(x >> (8 * i));
    };
    memcpy(out.data(), "glTF", 4);
    put(4, 2);
    put(8, (uint32_t)total);
    put(12, (uint32_t)jlen);
    put(16, 0x4E4F534Au);
    if (!text.empty()) memcpy(out.data() + 20, text.data(), text.size());
    for (size_t i = 20 + text.size(); i < 20 + jlen; i++) out[i] = ' ';
    if (bin) {
        put(20 + jlen, (uint32_t)blen);
        put(24 + jlen, 0x004E4942u);
        if (!bin->empty()) memcpy(out.data() + 28 + jlen, bin->data(), bin->size());
    }
    return out;
}

// ---- the core schema's type rules ---------------------------------------

namespace
{

constexpr double kMaxIndex = 2147483647.0;
const char *const kMeshopt[2] = {"EXT_meshopt_compression", "KHR_meshopt_compression"};

struct Checker {
    const Report &report;

    static bool is_int(const json &v)
    {
        if (v.is_number_integer()) return true;
        return v.is_number_float() && std::isfinite(v.get<double>()) &&
               v.get<double>() == std::floor(v.get<double>()) && std::fabs(v.get<double>()) < 9e15;
    }
    static double num(const json &v) { return v.get<double>(); }

    void integer(const json &o, const std::string &w, const char *k, bool required, double lo, double hi = 9e15)
    {
        if (!o.contains(k)) {
            if (required) report(w, std::string("required property \"") + k + "\" is missing");
            return;
        }
        const json &v = o[k];
        if (!is_int(v))
            report(w + "/" + k, "must be an integer");
        else if (num(v) < lo || num(v) > hi)
            report(w + "/" + k, "is out of range");
    }
    // An index into one of the document's arrays: tinygltf keeps them as int,
    // so 2^32 became 0 and 2^31 "absent".
    void index(const json &o, const std::string &w, const char *k, bool required = false)
    {
        if (!o.contains(k)) {
            if (required) report(w, std::string("required property \"") + k + "\" is missing");
            return;
        }
        if (!is_int(o[k]) || num(o[k]) < 0 || num(o[k]) > kMaxIndex)
            report(w + "/" + k, "must be an index (an integer in [0, 2^31 - 1])");
    }
    void number(const json &o, const std::string &w, const char *k, bool required = false, double lo = -INFINITY,
                double hi = INFINITY)
    {
        if (!o.contains(k)) {
            if (required) report(w, std::string("required property \"") + k + "\" is missing");
            return;
        }
        const json &v = o[k];
        if (!v.is_number())
            report(w + "/" + k, "must be a number");
        else if (!(num(v) >= lo && num(v) <= hi))
            report(w + "/" + k, "is out of range");
    }
    void string(const json &o, const std::string &w, const char *k, bool required = false)
    {
        if (!o.contains(k)) {
            if (required) report(w, std::string("required property \"") + k + "\" is missing");
            return;
        }
        if (!o[k].is_string()) report(w + "/" + k, "must be a string");
    }
    void boolean(const json &o, const std::string &w, const char *k)
    {
        if (o.contains(k) && !o[k].is_boolean()) report(w + "/" + k, "must be a boolean");
    }
    bool object(const json &o, const std::string &w, const char *k, bool required = false)
    {
        if (!o.contains(k)) {
            if (required) report(w, std::string("required property \"") + k + "\" is missing");
            return false;
        }
        if (!o[k].is_object()) {
            report(w + "/" + k, "must be an object");
            return false;
        }
        return true;
    }
    void numbers(const json &o, const std::string &w, const char *k, size_t n, bool integers = false)
    {
        if (!o.contains(k)) return;
        const json &v = o[k];
        if (!v.is_array() || (n && v.size() != n) || (!n && v.empty())) {
            report(w + "/" + k,
                   n ? "must be an array of " + std::to_string(n) + " numbers" : "must be a non-empty array");
            return;
        }
        for (size_t i = 0; i < v.size(); i++)
            if (integers ? !(is_int(v[i]) && num(v[i]) >= 0 && num(v[i]) <= kMaxIndex) : !v[i].is_number())
                report(w + "/" + k + "/" + std::to_string(i),
                       integers ? "must be an index (an integer in [0, 2^31 - 1])" : "must be a number");
    }
    void common(const json &o, const std::string &w)
    {
        string(o, w, "name");
        if (object(o, w, "extensions"))
            for (auto it = o["extensions"].begin(); it != o["extensions"].end(); ++it)
                if (!it.value().is_object()) report(w + "/extensions/" + it.key(), "an extension must be an object");
    }
    void texinfo(const json &o, const std::string &w, const char *k)
    {
        if (!object(o, w, k)) return;
        const json &t = o[k];
        std::string tw = w + "/" + k;
        index(t, tw, "index", true);
        integer(t, tw, "texCoord", false, 0, kMaxIndex);
        number(t, tw, "scale");
        number(t, tw, "strength");
        common(t, tw);
    }

    // Each root array as a list of objects; returns the array or null.
    const json *array(const json &root, const char *k)
    {
        if (!root.contains(k)) return nullptr;
        const json &a = root[k];
        if (!a.is_array()) {
            report(std::string("/") + k, "must be an array");
            return nullptr;
        }
        for (size_t i = 0; i < a.size(); i++)
            if (!a[i].is_object()) report(std::string("/") + k + "/" + std::to_string(i), "must be an object");
        return &a;
    }

    template <class F> void each(const json &root, const char *k, F f)
    {
        const json *a = array(root, k);
        if (!a) return;
        for (size_t i = 0; i < a->size(); i++)
            if ((*a)[i].is_object()) {
                std::string w = std::string("/") + k + "/" + std::to_string(i);
                common((*a)[i], w);
                f((*a)[i], w);
            }
    }

    /* Every buffer view inside its buffer's byteLength (tinygltf 2.7 hands
     * an image's view to the image loader unchecked: a view 2433 bytes long
     * at 840 of a 1636-byte buffer was read past the end; found by the
     * fuzzer). */
    void view_ranges(const json &j)
    {
        if (!j.contains("bufferViews") || !j["bufferViews"].is_array() || !j.contains("buffers") ||
            !j["buffers"].is_array())
            return;
        const json &bs = j["buffers"];
        for (size_t i = 0; i < j["bufferViews"].size(); i++) {
            const json &v = j["bufferViews"][i];
            if (!v.is_object() || !v.contains("buffer") || !is_int(v["buffer"]) || !v.contains("byteLength") ||
                !is_int(v["byteLength"]))
                continue;
            const double b = num(v["buffer"]);
            if (b < 0 || b > kMaxIndex) continue; /* reported as an index */
            if (b >= (double)bs.size()) {
                report("/bufferViews/" + std::to_string(i) + "/buffer", "buffer does not exist");
                continue;
            }
            const json &buf = bs[(size_t)b];
            if (!buf.is_object() || !buf.contains("byteLength") || !is_int(buf["byteLength"])) continue;
            const double off = v.contains("byteOffset") && is_int(v["byteOffset"]) ? num(v["byteOffset"]) : 0.0;
            if (off + num(v["byteLength"]) > num(buf["byteLength"]))
                report("/bufferViews/" + std::to_string(i),
                       "bytes " + std::to_string((long long)off) + " to " +
                           std::to_string((long long)(off + num(v["byteLength"]))) + " lie past buffer " +
                           std::to_string((long long)b) + " (" + std::to_string((long long)num(buf["byteLength"])) +
                           " bytes)");
        }
    }

    /* A bufferView's EXT_meshopt_compression (or KHR_meshopt_compression):
     * the types of its properties (the rules between them, the mode's and
     * the filter's names are the decoder's: meshopt_decode.h). */
    void meshopt(const json &o, const std::string &w)
    {
        if (!o.contains("extensions") || !o["extensions"].is_object()) return;
        const json &x = o["extensions"];
        if (x.contains(kMeshopt[0]) && x.contains(kMeshopt[1]))
            report(w + "/extensions", "has both EXT_meshopt_compression and KHR_meshopt_compression");
        for (const char *k : kMeshopt) {
            if (!x.contains(k) || !x[k].is_object()) continue; /* not an object: reported by common */
            const json &e = x[k];
            const std::string ew = w + "/extensions/" + k;
            index(e, ew, "buffer", true);
            integer(e, ew, "byteOffset", false, 0);
            integer(e, ew, "byteLength", true, 1);
            integer(e, ew, "byteStride", true, 1);
            integer(e, ew, "count", true, 1);
            string(e, ew, "mode", true);
            string(e, ew, "filter");
        }
    }

    /* KHR_lights_punctual's lights: a type the importer knows, and a spot
     * light's "spot" object (tinygltf's own text named no place) */
    void lights(const json &j)
    {
        if (!j.contains("extensions") || !j["extensions"].is_object() ||
            !j["extensions"].contains("KHR_lights_punctual"))
            return;
        const json &e = j["extensions"]["KHR_lights_punctual"];
        const std::string w = "/extensions/KHR_lights_punctual";
        if (!e.is_object() || !e.contains("lights")) return;
        if (!e["lights"].is_array()) {
            report(w + "/lights", "must be an array");
            return;
        }
        for (size_t i = 0; i < e["lights"].size(); i++) {
            const json &l = e["lights"][i];
            const std::string lw = w + "/lights/" + std::to_string(i);
            if (!l.is_object()) {
                report(lw, "must be an object");
                continue;
            }
            string(l, lw, "type", true);
            if (l.contains("type") && l["type"].is_string() && l["type"] == "spot" && !object(l, lw, "spot"))
                report(lw, "a spot light needs its \"spot\" object");
            number(l, lw, "intensity", false, 0.0);
            number(l, lw, "range", false, 0.0);
            numbers(l, lw, "color", 3);
        }
    }

    /* glTF 1.0 (version "1.x", or a number in files older than that) has
     * another schema throughout: one clear line instead of its first clash. */
    bool gltf1(const json &j)
    {
        if (!j.contains("asset") || !j["asset"].is_object() || !j["asset"].contains("version")) return false;
        const json &v = j["asset"]["version"];
        if (v.is_number()) return v.get<double>() < 2.0;
        return v.is_string() && !v.get<std::string>().empty() && v.get<std::string>()[0] == '1';
    }

    void run(const json &j)
    {
        if (gltf1(j)) {
            report("/asset/version", "this is glTF 1.0; radm reads glTF 2.0 (convert the file first)");
            return;
        }
        if (object(j, "", "asset", true)) {
            string(j["asset"], "/asset", "version", true);
            // glTF's rule: a major version this reader does not know is refused
            // ("3.0" was read as 2.0)
            const json &a = j["asset"];
            if (a.contains("version") && a["version"].is_string()) {
                const std::string v = a["version"].get<std::string>();
                if (v.size() < 3 || v.compare(0, 2, "2.") != 0 ||
                    v.find_first_not_of("0123456789", 2) != std::string::npos)
                    report("/asset/version", "\"" + v + "\" is not glTF 2.x (radm reads glTF 2.0)");
            }
        }
        index(j, "", "scene", false);
        lights(j);
        for (const char *k : {"extensionsUsed", "extensionsRequired"})
            if (j.contains(k)) {
                if (!j[k].is_array())
                    report(std::string("/") + k, "must be an array of strings");
                else
                    for (size_t i = 0; i < j[k].size(); i++)
                        if (!j[k][i].is_string())
                            report(std::string("/") + k + "/" + std::to_string(i), "must be a string");
            }
        common(j, "");
        each(j, "accessors", [&](const json &o, const std::string &w) {
            index(o, w, "bufferView", false);
            integer(o, w, "byteOffset", false, 0);
            integer(o, w, "componentType", true, 5120, 5126);
            integer(o, w, "count", true, 1);
            boolean(o, w, "normalized");
            string(o, w, "type", true);
            numbers(o, w, "min", 0);
            numbers(o, w, "max", 0);
            object(o, w, "sparse");
        });
        each(j, "buffers", [&](const json &o, const std::string &w) {
            string(o, w, "uri");
            integer(o, w, "byteLength", true, 1);
            for (const char *k : kMeshopt)
                if (o.contains("extensions") && o["extensions"].is_object() && o["extensions"].contains(k) &&
                    o["extensions"][k].is_object())
                    boolean(o["extensions"][k], w + "/extensions/" + k, "fallback");
        });
        each(j, "bufferViews", [&](const json &o, const std::string &w) {
            index(o, w, "buffer", true);
            integer(o, w, "byteOffset", false, 0);
            integer(o, w, "byteLength", true, 1);
            integer(o, w, "byteStride", false, 4, 252);
            integer(o, w, "target", false, 34962, 34963);
            meshopt(o, w);
        });
        each(j, "cameras", [&](const json &o, const std::string &w) {
            string(o, w, "type", true);
            if (object(o, w, "perspective")) {
                const json &p = o["perspective"];
                number(p, w + "/perspective", "yfov", true, 0);
                number(p, w + "/perspective", "znear", true, 0);
                number(p, w + "/perspective", "zfar", false, 0);
                number(p, w + "/perspective", "aspectRatio", false, 0);
            }
            if (object(o, w, "orthographic")) {
                const json &p = o["orthographic"];
                for (const char *k : {"xmag", "ymag", "zfar", "znear"}) number(p, w + "/orthographic", k, true);
            }
        });
        each(j, "images", [&](const json &o, const std::string &w) {
            string(o, w, "uri");
            string(o, w, "mimeType");
            index(o, w, "bufferView", false);
        });
        each(j, "materials", [&](const json &o, const std::string &w) {
            if (object(o, w, "pbrMetallicRoughness")) {
                const json &p = o["pbrMetallicRoughness"];
                std::string pw = w + "/pbrMetallicRoughness";
                numbers(p, pw, "baseColorFactor", 4);
                texinfo(p, pw, "baseColorTexture");
                number(p, pw, "metallicFactor", false, 0, 1);
                number(p, pw, "roughnessFactor", false, 0, 1);
                texinfo(p, pw, "metallicRoughnessTexture");
                common(p, pw);
            }
            texinfo(o, w, "normalTexture");
            texinfo(o, w, "occlusionTexture");
            texinfo(o, w, "emissiveTexture");
            numbers(o, w, "emissiveFactor", 3);
            string(o, w, "alphaMode");
            number(o, w, "alphaCutoff", false, 0);
            boolean(o, w, "doubleSided");
        });
        each(j, "meshes", [&](const json &o, const std::string &w) {
            if (!o.contains("primitives") || !o["primitives"].is_array() || o["primitives"].empty()) {
                report(w + "/primitives", "must be a non-empty array");
                return;
            }
            const json &ps = o["primitives"];
            for (size_t i = 0; i < ps.size(); i++) {
                std::string pw = w + "/primitives/" + std::to_string(i);
                if (!ps[i].is_object()) {
                    report(pw, "must be an object");
                    continue;
                }
                const json &p = ps[i];
                common(p, pw);
                if (object(p, pw, "attributes", true))
                    for (auto it = p["attributes"].begin(); it != p["attributes"].end(); ++it)
                        if (!is_int(it.value()) || num(it.value()) < 0 || num(it.value()) > kMaxIndex)
                            report(pw + "/attributes/" + it.key(), "must be an accessor index");
                index(p, pw, "indices", false);
                index(p, pw, "material", false);
                integer(p, pw, "mode", false, 0, 6);
            }
            numbers(o, w, "weights", 0);
        });
        each(j, "nodes", [&](const json &o, const std::string &w) {
            index(o, w, "camera", false);
            index(o, w, "mesh", false);
            index(o, w, "skin", false);
            numbers(o, w, "children", 0, true);
            numbers(o, w, "matrix", 16);
            numbers(o, w, "rotation", 4);
            numbers(o, w, "scale", 3);
            numbers(o, w, "translation", 3);
            numbers(o, w, "weights", 0);
        });
        each(j, "samplers", [&](const json &o, const std::string &w) {
            for (const char *k : {"magFilter", "minFilter", "wrapS", "wrapT"}) integer(o, w, k, false, 0);
        });
        each(j, "scenes", [&](const json &o, const std::string &w) { numbers(o, w, "nodes", 0, true); });
        each(j, "textures", [&](const json &o, const std::string &w) {
            index(o, w, "sampler", false);
            index(o, w, "source", false);
        });
        array(j, "skins");
        array(j, "animations");
        view_ranges(j);
    }
};

// Percent-decoding of a glTF URI into a filesystem path, and back.
std::string uri_decode(const std::string &s)
{
    std::string out;
    for (size_t i = 0; i < s.size(); i++) {
        if (s[i] == '%' && i + 2 < s.size() && isxdigit((unsigned char)s[i + 1]) && isxdigit((unsigned char)s[i + 2])) {
            out.push_back((char)std::stoi(s.substr(i + 1, 2), nullptr, 16));
            i += 2;
        } else {
            out.push_back(s[i]);
        }
    }
    return out;
}

std::string uri_encode(const std::string &s)
{
    std::string out;
    for (unsigned char c : s) {
        // ':' is encoded too: "a:b.radm" would read as a URI scheme
        if (isalnum(c) || strchr("-._~/!$&'()*+,;=@", c))
            out.push_back((char)c);
        else {
            char b[4];
            snprintf(b, sizeof b, "%%%02X", c);
            out += b;
        }
    }
    return out;
}

std::string folder_of(const char *path)
{
    fs::path p = fs::absolute(fs::path(path)).lexically_normal().parent_path();
    return p.string();
}

// A folder as an absolute, normal path without a trailing separator.
static fs::path folder(const std::string &dir)
{
    fs::path p = fs::absolute(fs::path(dir)).lexically_normal();
    return p.has_filename() || p == p.root_path() ? p : p.parent_path();
}

// True when p lies in folder (both absolute and normal): folder's components
// are a prefix of p's.
static bool within(const fs::path &p, const fs::path &folder)
{
    auto a = p.begin(), b = folder.begin();
    for (; b != folder.end(); ++a, ++b) {
        if (a == p.end() || *a != *b) return false;
    }
    return true;
}

} // namespace

std::string resolve_uri(const std::string &u, const std::string &dir, const std::string &where)
{
    if (u.compare(0, 5, "data:") == 0) return std::string();
    if (u.empty()) fail(RADM_ERROR_MALFORMED, where, "is empty");
    const size_t colon = u.find(':'), slash = u.find('/');
    if (colon != std::string::npos && (slash == std::string::npos || colon < slash))
        fail(RADM_ERROR_MALFORMED, where, "has a scheme (%.32s): only data: URIs and relative paths are read",
             u.substr(0, colon + 1).c_str());
    const std::string d = uri_decode(u);
    if (d.find('\0') != std::string::npos)
        fail(RADM_ERROR_MALFORMED, where, "holds %%00 (a NUL), which would cut the file name short");
    if (u[0] == '/' || d[0] == '/')
        fail(RADM_ERROR_MALFORMED, where, "is an absolute path; a URI names a file relative to the glTF's folder");
    radm_gltf_limits limits;
    radm_gltf_get_limits(&limits);
    const fs::path base = folder(dir), root = limits.root ? folder(limits.root) : base;
    const fs::path file = (base / d).lexically_normal();
    if (!within(file, root))
        fail(RADM_ERROR_MALFORMED, where,
             "leads out of %.900s, the folder the glTF's files must stay in (--asset-root names another)",
             root.c_str());
    // A link inside the folder that points out of it escapes as well.
    std::error_code ec;
    // The joined path, not the lexically normal one: "link/.." is where the
    // link points, then up, as the system resolves it.
    const fs::path real = fs::weakly_canonical(base / d, ec), real_root = fs::weakly_canonical(root, ec);
    if (!ec && !within(real, real_root))
        fail(RADM_ERROR_MALFORMED, where,
             "leads through a symbolic link to %.900s, out of %.900s (--asset-root names another folder)", real.c_str(),
             real_root.c_str());
    return file.string();
}

namespace
{

// The shortest decimal that reads back as the same float, as a double: so
// 0.04f is written "0.04", not "0.03999999910593033".
double short_float(float f)
{
    char buf[32];
    for (int prec = 1; prec <= 9; prec++) {
        snprintf(buf, sizeof buf, "%.*g", prec, (double)f);
        if ((float)strtod(buf, nullptr) == f) break;
    }
    return strtod(buf, nullptr);
}

static std::string jptr(const char *a, size_t i) { return std::string("/") + a + "/" + std::to_string(i); }

// A file the baked glTF needs beside it: its buffers and images, copied
// from the input's folder when the output lands in another (from), or
// bytes made by the conversion to .gltf (the GLB's BIN chunk as a .bin).
struct Copy {
    std::string from, to;
    std::vector<unsigned char> data; // used when from is empty
};

// The bytes of a data: URI (base64 or percent-encoded) and its media type.
static std::vector<unsigned char> data_uri_bytes(const std::string &u, const std::string &where, std::string *media)
{
    const size_t comma = u.find(',');
    if (comma == std::string::npos) fail(RADM_ERROR_MALFORMED, where, "a data: URI without a comma");
    const std::string head = u.substr(5, comma - 5), body = u.substr(comma + 1);
    const bool b64 = head.size() >= 7 && head.compare(head.size() - 7, 7, ";base64") == 0;
    if (media) *media = head.substr(0, head.find(';'));
    std::vector<unsigned char> out;
    if (!b64) {
        const std::string d = uri_decode(body);
        out.assign(d.begin(), d.end());
        return out;
    }
    out.reserve(body.size() / 4 * 3);
    uint32_t acc = 0;
    int bits = 0;
    for (size_t i = 0; i < body.size(); i++) {
        const char c = body[i];
        int v = c >= 'A' && c <= 'Z'   ? c - 'A'
                : c >= 'a' && c <= 'z' ? c - 'a' + 26
                : c >= '0' && c <= '9' ? c - '0' + 52
                : c == '+' || c == '-' ? 62
                : c == '/' || c == '_' ? 63
                                       : -1;
        if (c == '=') break;
        if (v < 0) fail(RADM_ERROR_MALFORMED, where, "a data: URI with a character base64 does not have at %zu", i);
        acc = (acc << 6) | (uint32_t)v;
        bits += 6;
        if (bits >= 8) {
            bits -= 8;
            out.push_back((unsigned char)(acc >> bits));
        }
    }
    return out;
}

// The bytes a buffer or image URI names (a data: URI or a file in dir).
static std::vector<unsigned char> uri_bytes(const std::string &u, const std::string &dir, const std::string &where,
                                            std::string *media)
{
    if (u.compare(0, 5, "data:") == 0) return data_uri_bytes(u, where, media);
    const std::string file = resolve_uri(u, dir, where);
    if (media) media->clear();
    try {
        return read_file(file.c_str());
    } catch (const Failure &f) {
        fail(f.code, where, "%.900s: %s", file.c_str(), f.message.c_str());
    }
    return {};
}

// An image's media type by its bytes, as glTF names them (an image in a
// bufferView must say it); empty when it is none of those.
static std::string sniff_image(const std::vector<unsigned char> &b)
{
    if (b.size() >= 8 && memcmp(b.data(), "\x89PNG\r\n\x1a\n", 8) == 0) return "image/png";
    if (b.size() >= 3 && b[0] == 0xFF && b[1] == 0xD8 && b[2] == 0xFF) return "image/jpeg";
    if (b.size() >= 12 && memcmp(b.data(), "RIFF", 4) == 0 && memcmp(b.data() + 8, "WEBP", 4) == 0) return "image/webp";
    if (b.size() >= 12 && memcmp(b.data(), "\xABKTX 20\xBB\r\n\x1a\n", 12) == 0) return "image/ktx2";
    return "";
}

// A buffer index and the byteOffset beside it, moved by the packing.
static void rebase(json &o, const std::vector<int64_t> &to, const std::vector<uint64_t> &shift,
                   const std::string &where)
{
    if (!o.contains("buffer") || !o["buffer"].is_number_unsigned()) return;
    const uint64_t b = o["buffer"].get<uint64_t>();
    if (b >= to.size())
        fail(RADM_ERROR_MALFORMED, where + "/buffer", "buffer %llu does not exist", (unsigned long long)b);
    const uint64_t off =
        o.contains("byteOffset") && o["byteOffset"].is_number_unsigned() ? o["byteOffset"].get<uint64_t>() : 0;
    o["buffer"] = to[b];
    if (shift[b] || o.contains("byteOffset")) o["byteOffset"] = off + shift[b];
}

// .gltf in, .glb out: every buffer and image with a URI (a file or a data:
// URI) goes into the BIN chunk (8-byte aligned), as glTF-Transform's copy
// does; the views (and EXT_meshopt_compression's own buffer references)
// follow. A buffer without a URI (a meshopt fallback, which has no bytes)
// stays one, after the BIN chunk's.
static void pack_glb(Document &doc, const std::string &in_dir)
{
    json &j = doc.json;
    std::vector<unsigned char> bin;
    auto put = [&](const std::vector<unsigned char> &b) {
        const size_t at = (bin.size() + 7) & ~(size_t)7;
        if (b.size() > kMaxFileBytes || at + b.size() > 0xFFFFFFF0ull)
            fail(RADM_ERROR_TOO_LARGE, "", "the buffers and images do not fit a GLB (4 GiB)");
        bin.resize(at, 0);
        bin.insert(bin.end(), b.begin(), b.end());
        return (uint64_t)at;
    };
    json bufs = j.contains("buffers") && j["buffers"].is_array() ? j["buffers"] : json::array();
    std::vector<int64_t> to(bufs.size(), 0);
    std::vector<uint64_t> shift(bufs.size(), 0);
    json kept = json::array({json::object()});
    for (size_t i = 0; i < bufs.size(); i++) {
        const std::string where = jptr("buffers", i);
        if (!bufs[i].contains("uri")) {
            to[i] = (int64_t)kept.size();
            kept.push_back(bufs[i]);
            continue;
        }
        std::vector<unsigned char> b = uri_bytes(bufs[i]["uri"].get<std::string>(), in_dir, where + "/uri", nullptr);
        const uint64_t len = bufs[i].contains("byteLength") ? bufs[i]["byteLength"].get<uint64_t>() : b.size();
        if (len > b.size())
            fail(RADM_ERROR_TRUNCATED, where + "/byteLength", "says %llu bytes, the data has %zu",
                 (unsigned long long)len, b.size());
        b.resize((size_t)len);
        shift[i] = put(b);
    }
    if (j.contains("bufferViews") && j["bufferViews"].is_array())
        for (size_t v = 0; v < j["bufferViews"].size(); v++) {
            json &bv = j["bufferViews"][v];
            rebase(bv, to, shift, jptr("bufferViews", v));
            for (const char *e : {"EXT_meshopt_compression", "KHR_meshopt_compression"})
                if (bv.contains("extensions") && bv["extensions"].contains(e))
                    rebase(bv["extensions"][e], to, shift, jptr("bufferViews", v) + "/extensions/" + e);
        }
    if (j.contains("images") && j["images"].is_array())
        for (size_t i = 0; i < j["images"].size(); i++) {
            json &im = j["images"][i];
            if (!im.contains("uri")) continue;
            std::string media;
            const std::string where = jptr("images", i) + "/uri";
            std::vector<unsigned char> b = uri_bytes(im["uri"].get<std::string>(), in_dir, where, &media);
            if (!im.contains("mimeType")) {
                const std::string sniffed = sniff_image(b);
                if (sniffed.empty() && media.compare(0, 6, "image/") != 0)
                    fail(RADM_ERROR_UNSUPPORTED, where,
                         "is not a PNG, JPEG, WebP or KTX2 image, so a .glb cannot say its mimeType");
                im["mimeType"] = sniffed.empty() ? media : sniffed;
            }
            if (!j.contains("bufferViews")) j["bufferViews"] = json::array();
            const uint64_t at = put(b);
            j["bufferViews"].push_back(json::object({{"buffer", 0}, {"byteOffset", at}, {"byteLength", b.size()}}));
            im.erase("uri");
            im["bufferView"] = j["bufferViews"].size() - 1;
        }
    kept[0]["byteLength"] = bin.size();
    j["buffers"] = kept;
    doc.binary = true;
    doc.has_bin = true;
    doc.bin = std::move(bin);
}

// .glb in, .gltf out: the BIN chunk becomes OUT-stem.bin beside the output
// (images in views stay in views, which a .gltf may have too).
static void unpack_glb(Document &doc, const char *in_path, const char *out_path, std::vector<Copy> &copies)
{
    json &j = doc.json;
    doc.binary = false;
    if (!doc.has_bin || !j.contains("buffers") || !j["buffers"].is_array() || j["buffers"].empty() ||
        j["buffers"][0].contains("uri"))
        return;
    const fs::path out = fs::absolute(fs::path(out_path)).lexically_normal();
    const std::string name = out.stem().string() + ".bin";
    const uint64_t len = j["buffers"][0].contains("byteLength") ? j["buffers"][0]["byteLength"].get<uint64_t>() : 0;
    std::vector<unsigned char> b(doc.bin.begin(), doc.bin.begin() + (ptrdiff_t)std::min<uint64_t>(len, doc.bin.size()));
    j["buffers"][0]["uri"] = uri_encode(name);
    const std::string to = (out.parent_path() / name).string();
    for (const Copy &c : copies)
        if (c.to == to)
            fail(RADM_ERROR_INVALID_ARGUMENT, "", "%.900s would be both %.900s's BIN chunk and a copy of %.900s",
                 to.c_str(), in_path, c.from.c_str());
    copies.push_back({"", to, std::move(b)});
    doc.has_bin = false;
    doc.bin.clear();
}


// The bytes of the baked glTF; the caller copies what copies lists, then
// writes the bytes atomically.
std::vector<unsigned char> baked_bytes(const char *in_path, const char *out_path, const radm_gltf_transfer_ref *ref,
                                       std::vector<Copy> &copies)
{
    if (!ref || (!ref->embed && (!ref->uri || !*ref->uri)))
        fail(RADM_ERROR_INVALID_ARGUMENT, "", "no .radm uri (or embedded bytes) given");
    if (!(ref->voxel_size > 0) || !std::isfinite(ref->voxel_size) || ref->patch_count == 0 || !ref->grid_dims[0] ||
        !ref->grid_dims[1] || !ref->grid_dims[2] || (ref->node_count && !ref->nodes))
        fail(RADM_ERROR_INVALID_ARGUMENT, "", "voxel size, grid dims, patch count or nodes are not valid");
    for (int c = 0; c < 3; c++)
        if (!std::isfinite(ref->grid_origin[c])) fail(RADM_ERROR_INVALID_ARGUMENT, "", "grid origin is not finite");
    Document doc;
    read_document(in_path, doc);
    std::string problems;
    check_schema(doc.json, [&](const std::string &w, const std::string &m) {
        if (problems.empty()) problems = w + ": " + m;
    });
    if (!problems.empty()) fail(RADM_ERROR_MALFORMED, "", "input: %s", problems.c_str());
    // The output's form is its name's: .glb in, .gltf out (or the reverse)
    // converts, as glTF-Transform's copy does.
    bool out_glb = std::string(out_path).size() >= 4 && strcasecmp(out_path + strlen(out_path) - 4, ".glb") == 0;
    const bool unpack = !out_glb && doc.binary;
    if (out_glb && !doc.binary) pack_glb(doc, folder_of(in_path));
    json &j = doc.json;
    size_t nodes = j.contains("nodes") ? j["nodes"].size() : 0;
    for (uint32_t i = 0; i < ref->node_count; i++)
        if (ref->nodes[i] >= nodes) fail(RADM_ERROR_INVALID_ARGUMENT, "", "node %u does not exist", ref->nodes[i]);

    // When the output lands in another folder, the buffers and images in
    // the input's folder are copied beside it under the same URIs, so the
    // baked glTF reads nothing outside its own folder (docs/CLI.md, "URIs").
    // A file outside the input's folder (allowed by --asset-root) is
    // referenced where it is.
    std::string in_dir = folder_of(in_path), out_dir = folder_of(out_path);
    if (in_dir != out_dir)
        for (const char *k : {"buffers", "images"}) {
            if (!j.contains(k)) continue;
            for (size_t i = 0; i < j[k].size(); i++) {
                json &o = j[k][i];
                if (!o.contains("uri") || !o["uri"].is_string()) continue;
                const std::string u = o["uri"].get<std::string>();
                const std::string from =
                    resolve_uri(u, in_dir, "/" + std::string(k) + "/" + std::to_string(i) + "/uri");
                if (from.empty()) continue; /* data: */
                const fs::path rel = fs::path(from).lexically_relative(in_dir);
                if (!rel.empty() && *rel.begin() != "..") {
                    const std::string to = (fs::path(out_dir) / rel).string();
                    bool listed = false;
                    for (const Copy &c : copies) listed = listed || c.to == to;
                    if (!listed) copies.push_back({from, to, {}});
                } else {
                    o["uri"] = uri_encode(fs::path(from).lexically_relative(out_dir).generic_string());
                }
            }
        }

    if (unpack) unpack_glb(doc, in_path, out_path, copies); // after the copies: its .bin is made, not copied

    json ext = json::object();
    if (ref->embed) {
        if (!doc.binary) fail(RADM_ERROR_INVALID_ARGUMENT, "", "only a .glb can embed the .radm");
        if (!j.contains("buffers")) j["buffers"] = json::array();
        if (j["buffers"].empty()) {
            j["buffers"].push_back(json::object({{"byteLength", 0}}));
            doc.has_bin = true;
            doc.bin.clear();
        }
        if (j["buffers"][0].contains("uri") || !doc.has_bin)
            fail(RADM_ERROR_INVALID_ARGUMENT, "/buffers/0", "buffer 0 is not the GLB BIN chunk; cannot embed");
        // 8-byte alignment so a reader can hand the bytes to radm_parse in place.
        size_t offset = (doc.bin.size() + 7) & ~(size_t)7;
        if (ref->byte_length > 0xFFFFFFFFull - offset) fail(RADM_ERROR_TOO_LARGE, "", "the .radm does not fit a GLB");
        doc.bin.resize(offset, 0);
        const unsigned char *src = static_cast<const unsigned char *>(ref->embed);
        doc.bin.insert(doc.bin.end(), src, src + ref->byte_length);
        j["buffers"][0]["byteLength"] = doc.bin.size();
        if (!j.contains("bufferViews")) j["bufferViews"] = json::array();
        j["bufferViews"].push_back(
            json::object({{"buffer", 0}, {"byteOffset", offset}, {"byteLength", ref->byte_length}}));
        ext["bufferView"] = j["bufferViews"].size() - 1;
    } else {
        ext["uri"] = uri_encode(ref->uri); // "my scene.radm" -> "my%20scene.radm"
    }
    ext["byteLength"] = ref->byte_length;
    char hex[65];
    radm_sha256_hex(ref->sha256, hex);
    ext["sha256"] = hex;
    ext["gridOrigin"] = json::array(
        {short_float(ref->grid_origin[0]), short_float(ref->grid_origin[1]), short_float(ref->grid_origin[2])});
    ext["voxelSize"] = short_float(ref->voxel_size);
    ext["gridDims"] = json::array({ref->grid_dims[0], ref->grid_dims[1], ref->grid_dims[2]});
    ext["patchCount"] = ref->patch_count;
    json list = json::array();
    for (uint32_t i = 0; i < ref->node_count; i++) list.push_back(ref->nodes[i]);
    ext["nodes"] = list;
    if (!j.contains("extensions")) j["extensions"] = json::object();
    j["extensions"][kExt] = ext;
    if (!j.contains("extensionsUsed")) j["extensionsUsed"] = json::array();
    bool listed = false;
    for (const json &e : j["extensionsUsed"]) listed = listed || e == kExt;
    if (!listed) j["extensionsUsed"].push_back(kExt);
    if (j.contains("extensionsRequired")) {
        json &r = j["extensionsRequired"];
        for (size_t i = r.size(); i-- > 0;)
            if (r[i] == kExt) r.erase(i);
    }

    std::vector<unsigned char> bytes;
    if (doc.binary) {
        bytes = glb_bytes(j.dump(), doc.has_bin ? &doc.bin : nullptr);
    } else {
        std::string text = j.dump(2) + "\n";
        bytes.assign(text.begin(), text.end());
    }
    return bytes;
}

void check_transfer(const Document &doc, const char *path, radm_gltf_transfer_info *info, Checker &c)
{
    const json &j = doc.json;
    if (!j.contains("extensions") || !j["extensions"].is_object() || !j["extensions"].contains(kExt)) {
        bool listed = false;
        if (j.contains("extensionsUsed") && j["extensionsUsed"].is_array())
            for (const json &e : j["extensionsUsed"]) listed = listed || e == kExt;
        if (listed) c.report("/extensionsUsed", std::string(kExt) + " is listed but the root has no such extension");
        return;
    }
    info->present = 1;
    std::string w = std::string("/extensions/") + kExt;
    const json &e = j["extensions"][kExt];
    if (!e.is_object()) return; // reported by the common rules
    bool used = false, required = false;
    if (j.contains("extensionsUsed") && j["extensionsUsed"].is_array())
        for (const json &x : j["extensionsUsed"]) used = used || x == kExt;
    if (j.contains("extensionsRequired") && j["extensionsRequired"].is_array())
        for (const json &x : j["extensionsRequired"]) required = required || x == kExt;
    if (!used) c.report("/extensionsUsed", std::string(kExt) + " must be listed in extensionsUsed");
    if (required)
        c.report("/extensionsRequired",
                 std::string(kExt) + " must not be required: viewers without it still show the scene");
    bool has_uri = e.contains("uri"), has_bv = e.contains("bufferView");
    if (has_uri == has_bv) c.report(w, "exactly one of \"uri\" and \"bufferView\" must be given");
    if (has_uri) {
        if (!e["uri"].is_string() || e["uri"].get<std::string>().empty())
            c.report(w + "/uri", "must be a non-empty string");
        else if (e["uri"].get<std::string>().compare(0, 5, "data:") == 0)
            c.report(w + "/uri", "must name a file (a relative URI; a .glb embeds through bufferView)");
        else {
            const std::string u = e["uri"].get<std::string>();
            try {
                const std::string p = resolve_uri(u, folder_of(path), w + "/uri");
                if (u.size() >= sizeof info->uri || p.size() >= sizeof info->radm_path)
                    fail(RADM_ERROR_MALFORMED, w + "/uri", "is longer than %zu bytes", sizeof info->uri - 1);
                snprintf(info->uri, sizeof info->uri, "%s", u.c_str());
                snprintf(info->radm_path, sizeof info->radm_path, "%s", p.c_str());
            } catch (const Failure &f) {
                c.report(f.where, f.message);
            }
        }
    }
    info->buffer_view = -1;
    if (has_bv) {
        c.index(e, w, "bufferView", true);
        if (Checker::is_int(e["bufferView"])) {
            size_t n = j.contains("bufferViews") && j["bufferViews"].is_array() ? j["bufferViews"].size() : 0;
            if ((double)e["bufferView"].get<double>() >= (double)n)
                c.report(w + "/bufferView", "bufferView does not exist");
            else
                info->buffer_view = e["bufferView"].get<int64_t>();
        }
    }
    c.integer(e, w, "byteLength", true, 1);
    if (e.contains("byteLength") && Checker::is_int(e["byteLength"]) && e["byteLength"].get<double>() >= 1)
        info->byte_length = (uint64_t)e["byteLength"].get<double>();
    if (!e.contains("sha256"))
        c.report(w, "required property \"sha256\" is missing");
    else {
        uint8_t d[32];
        if (!e["sha256"].is_string() || !radm_sha256_parse_hex(e["sha256"].get<std::string>().c_str(), d))
            c.report(w + "/sha256", "must be 64 hexadecimal digits");
        else
            radm_sha256_hex(d, info->sha256);
    }
    c.numbers(e, w, "gridOrigin", 3);
    if (!e.contains("gridOrigin"))
        c.report(w, "required property \"gridOrigin\" is missing");
    else if (e["gridOrigin"].is_array() && e["gridOrigin"].size() == 3)
        for (int k = 0; k < 3; k++)
            if (e["gridOrigin"][(size_t)k].is_number()) info->grid_origin[k] = e["gridOrigin"][(size_t)k].get<float>();
    c.number(e, w, "voxelSize", true, 0);
    if (e.contains("voxelSize") && e["voxelSize"].is_number()) {
        info->voxel_size = e["voxelSize"].get<float>();
        if (!(info->voxel_size > 0)) c.report(w + "/voxelSize", "must be greater than 0");
    }
    if (!e.contains("gridDims"))
        c.report(w, "required property \"gridDims\" is missing");
    else if (!e["gridDims"].is_array() || e["gridDims"].size() != 3)
        c.report(w + "/gridDims", "must be an array of 3 integers");
    else
        for (size_t k = 0; k < 3; k++) {
            const json &v = e["gridDims"][k];
            if (!Checker::is_int(v) || v.get<double>() < 1 || v.get<double>() > 4294967295.0)
                c.report(w + "/gridDims/" + std::to_string(k), "must be an integer >= 1");
            else
                info->grid_dims[k] = (uint32_t)v.get<double>();
        }
    c.integer(e, w, "patchCount", true, 1, 4294967295.0);
    if (e.contains("patchCount") && Checker::is_int(e["patchCount"]) && e["patchCount"].get<double>() >= 1)
        info->patch_count = (uint32_t)e["patchCount"].get<double>();
    if (!e.contains("nodes"))
        c.report(w, "required property \"nodes\" is missing");
    else if (!e["nodes"].is_array())
        c.report(w + "/nodes", "must be an array of node indices");
    else {
        size_t n = j.contains("nodes") && j["nodes"].is_array() ? j["nodes"].size() : 0;
        const json &ns = e["nodes"];
        for (size_t k = 0; k < ns.size(); k++) {
            if (!Checker::is_int(ns[k]) || ns[k].get<double>() < 0 || ns[k].get<double>() >= (double)n)
                c.report(w + "/nodes/" + std::to_string(k), "must be the index of an existing node");
            for (size_t q = 0; q < k; q++)
                if (ns[q] == ns[k]) c.report(w + "/nodes/" + std::to_string(k), "repeats an earlier node");
        }
        info->node_count = (uint32_t)ns.size();
    }
}

radm_result to_error(radm_error *err, const char *path, const Failure &f)
{
    return radm_error_set(err, f.code, path ? path : "", f.where.c_str(), UINT64_MAX, "%s", f.message.c_str());
}

} // namespace

void check_file_uris(const nlohmann::ordered_json &j, const std::string &dir)
{
    for (const char *k : {"buffers", "images"}) {
        if (!j.contains(k) || !j[k].is_array()) continue;
        for (size_t i = 0; i < j[k].size(); i++) {
            const json &o = j[k][i];
            if (!o.is_object() || !o.contains("uri") || !o["uri"].is_string()) continue;
            const std::string u = o["uri"].get<std::string>(), where = "/" + std::string(k) + "/" + std::to_string(i);
            const std::string file = resolve_uri(u, dir, where + "/uri");
            if (file.empty()) continue; /* data: */
            struct stat st;
            if (stat(file.c_str(), &st) != 0) continue; /* missing: the importer's own message */
            if (!S_ISREG(st.st_mode))
                fail(RADM_ERROR_MALFORMED, where + "/uri", "names %s, which is not a regular file", file.c_str());
            if (std::string(k) != "buffers" || !o.contains("byteLength") || !o["byteLength"].is_number()) continue;
            const double want = o["byteLength"].get<double>();
            // a buffer is read whole: its size is checked before, and must be
            // byteLength exactly (as tinygltf reads it)
            if ((double)st.st_size != want)
                fail((double)st.st_size < want ? RADM_ERROR_TRUNCATED : RADM_ERROR_MALFORMED, where + "/byteLength",
                     "says %.0f bytes but %s has %lld", want, file.c_str(), (long long)st.st_size);
        }
    }
}

void check_schema(const nlohmann::ordered_json &j, const Report &report)
{
    Checker c{report};
    c.run(j);
}

} // namespace radm_gltf

using namespace radm_gltf;

// Runs f, turning what it throws into an error record: a Failure or no
// memory names path, anything else names other_path with class other.
template <class F>
static radm_result guarded(const char *path, const char *other_path, radm_result other, radm_error *err, F &&f)
{
    try {
        return f();
    } catch (const Failure &fl) {
        return to_error(err, path, fl);
    } catch (const std::bad_alloc &) {
        return radm_error_set(err, RADM_ERROR_OUT_OF_MEMORY, path, "", UINT64_MAX, "out of memory");
    } catch (const std::exception &e) {
        return radm_error_set(err, other, other_path, "", UINT64_MAX, "%s", e.what());
    } catch (...) {
        return radm_error_set(err, other, other_path, "", UINT64_MAX, "unknown failure");
    }
}

// Inodes of every file the glTF at path reads or names (none when it does
// not exist or cannot be read).
static std::vector<std::pair<dev_t, ino_t>> files_of(const char *path)
{
    std::vector<std::pair<dev_t, ino_t>> ids;
    struct stat st;
    if (stat(path, &st) != 0) return ids;
    radm_error e;
    memset(&e, 0, sizeof e);
    auto add = [](void *user, const char *file) {
        struct stat fst;
        if (stat(file, &fst) == 0)
            static_cast<std::vector<std::pair<dev_t, ino_t>> *>(user)->push_back({fst.st_dev, fst.st_ino});
    };
    (void)radm_gltf_files(path, add, &ids, &e);
    return ids;
}

// The copies baked_bytes asked for. A file already at the destination is
// kept when it is the source or has its bytes, replaced when the glTF being
// replaced (out_path) named it, and otherwise refused: it belongs to
// something else (another scene's buffer of the same name). A destination
// the input itself reads is refused too.
static void copy_files(const char *in_path, const char *out_path, const std::vector<Copy> &copies,
                       std::vector<std::string> &made, bool dry)
{
    if (copies.empty()) return;
    const auto inputs = files_of(in_path), owned = files_of(out_path);
    auto has = [](const std::vector<std::pair<dev_t, ino_t>> &v, const struct stat &st) {
        for (const auto &id : v)
            if (id.first == st.st_dev && id.second == st.st_ino) return true;
        return false;
    };
    for (const Copy &c : copies) {
        struct stat src;
        // a missing file (a texture: the load warned and went on without
        // it) stays missing beside the output as it was beside the input
        if (!c.from.empty() && stat(c.from.c_str(), &src) != 0) continue;
        const std::string what = c.from.empty() ? std::string(in_path) + "'s BIN chunk" : c.from;
        std::vector<unsigned char> data;
        try {
            data = c.from.empty() ? c.data : read_file(c.from.c_str());
        } catch (const Failure &f) {
            fail(f.code, "", "%.900s: %s", c.from.c_str(), f.message.c_str());
        }
        struct stat st;
        const bool exists = stat(c.to.c_str(), &st) == 0;
        if (exists) {
            struct stat sst;
            if (!c.from.empty() && stat(c.from.c_str(), &sst) == 0 && sst.st_dev == st.st_dev &&
                sst.st_ino == st.st_ino)
                continue;
            if (has(inputs, st))
                fail(RADM_ERROR_INVALID_ARGUMENT, "",
                     "copying %.900s beside the output would replace %.900s, which the input reads; choose another -o",
                     what.c_str(), c.to.c_str());
            if (S_ISREG(st.st_mode) && (uint64_t)st.st_size == data.size()) {
                std::vector<unsigned char> old = read_file(c.to.c_str());
                if (old == data) continue;
            }
            if (!has(owned, st))
                fail(
                    RADM_ERROR_INVALID_ARGUMENT, "",
                    "%.900s exists and is not %.900s, which the baked glTF needs there; remove it or choose another -o",
                    c.to.c_str(), what.c_str());
        }
        if (dry) continue;
        std::error_code ec;
        fs::create_directories(fs::path(c.to).parent_path(), ec);
        radm_error e;
        memset(&e, 0, sizeof e);
        if (radm_write_file_atomic(c.to.c_str(), data.data(), data.size(), &e) != RADM_OK)
            fail(e.code, "", "copying %.900s: %s", what.c_str(), e.message);
        if (!exists) made.push_back(c.to);
    }
}

extern "C" radm_result radm_gltf_write_baked(const char *in_path, const char *out_path,
                                             const radm_gltf_transfer_ref *ref, radm_error *err)
{
    if (!in_path || !out_path)
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "", UINT64_MAX, "needs in and out paths");
    std::vector<std::string> made; // copies that did not exist before: removed again on failure
    radm_result rc = guarded(in_path, out_path, RADM_ERROR_IO, err, [&]() -> radm_result {
        std::vector<Copy> copies;
        std::vector<unsigned char> bytes = baked_bytes(in_path, out_path, ref, copies);
        copy_files(in_path, out_path, copies, made, false);
        // The container library's atomic write: temporary file in the same
        // folder, fsync, rename, fsync of the folder.
        return radm_write_file_atomic(out_path, bytes.data(), bytes.size(), err);
    });
    if (rc != RADM_OK)
        for (const std::string &f : made) unlink(f.c_str());
    return rc;
}

extern "C" radm_result radm_gltf_check_output(const char *in_path, const char *out_path, radm_error *err)
{
    if (!in_path || !out_path)
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "", UINT64_MAX, "needs in and out paths");
    return guarded(in_path, out_path, RADM_ERROR_IO, err, [&]() -> radm_result {
        radm_gltf_transfer_ref ref;
        memset(&ref, 0, sizeof ref);
        ref.uri = "check.radm";
        ref.voxel_size = 1;
        ref.patch_count = 1;
        ref.grid_dims[0] = ref.grid_dims[1] = ref.grid_dims[2] = 1;
        std::vector<Copy> copies;
        std::vector<std::string> made;
        (void)baked_bytes(in_path, out_path, &ref, copies);
        copy_files(in_path, out_path, copies, made, true);
        return RADM_OK;
    });
}

extern "C" int radm_gltf_check(const char *path, radm_gltf_transfer_info *info, radm_gltf_problem_fn report, void *user)
{
    radm_gltf_transfer_info scratch;
    if (!info) info = &scratch;
    memset(info, 0, sizeof *info);
    info->buffer_view = -1;
    int count = 0;
    Report r = [&](const std::string &w, const std::string &m) {
        count++;
        if (report) report(user, w.c_str(), m.c_str());
    };
    try {
        Document doc;
        read_document(path, doc);
        Checker c{r};
        c.run(doc.json);
        check_transfer(doc, path, info, c);
    } catch (const Failure &f) {
        r(f.where, f.message);
    } catch (const std::bad_alloc &) {
        r("", "out of memory");
    } catch (const std::exception &e) {
        r("", e.what());
    } catch (...) {
        r("", "unknown failure");
    }
    return count;
}

extern "C" radm_result radm_gltf_embedded_radm(const char *path, uint8_t **data, uint64_t *size, radm_error *err)
{
    if (data) *data = nullptr;
    if (size) *size = 0;
    if (!path || !data || !size)
        return radm_error_set(err, RADM_ERROR_INVALID_ARGUMENT, "", "", UINT64_MAX, "needs path, data and size");
    return guarded(path, path, RADM_ERROR_MALFORMED, err, [&]() -> radm_result {
        Document doc;
        read_document(path, doc);
        radm_gltf_transfer_info info;
        memset(&info, 0, sizeof info);
        std::string first;
        Report r = [&](const std::string &w, const std::string &m) {
            if (first.empty()) first = w + ": " + m;
        };
        Checker c{r};
        check_transfer(doc, path, &info, c);
        if (!first.empty()) fail(RADM_ERROR_MALFORMED, "", "%s", first.c_str());
        if (info.buffer_view < 0) fail(RADM_ERROR_INVALID_ARGUMENT, "", "the .radm is referenced by uri, not embedded");
        const json &bv = doc.json["bufferViews"][(size_t)info.buffer_view];
        std::string w = "/bufferViews/" + std::to_string(info.buffer_view);
        if (!bv.contains("buffer") || bv["buffer"] != 0 || !doc.has_bin)
            fail(RADM_ERROR_MALFORMED, w, "must lie in the GLB BIN chunk (buffer 0)");
        uint64_t off =
            bv.contains("byteOffset") && bv["byteOffset"].is_number_unsigned() ? bv["byteOffset"].get<uint64_t>() : 0;
        uint64_t len =
            bv.contains("byteLength") && bv["byteLength"].is_number_unsigned() ? bv["byteLength"].get<uint64_t>() : 0;
        if (off > doc.bin.size() || len > doc.bin.size() - off)
            fail(RADM_ERROR_TRUNCATED, w, "lies past the BIN chunk (%zu bytes)", doc.bin.size());
        uint8_t *p = (uint8_t *)malloc(len ? len : 1);
        if (!p) throw std::bad_alloc();
        memcpy(p, doc.bin.data() + off, len);
        *data = p;
        *size = len;
        return RADM_OK;
    });
}

extern "C" radm_result radm_gltf_files(const char *path, radm_gltf_file_fn fn, void *user, radm_error *err)
{
    return guarded(path, path, RADM_ERROR_IO, err, [&]() -> radm_result {
        Document doc;
        read_document(path, doc);
        const json &j = doc.json;
        std::string dir = folder_of(path);
        fn(user, path);
        // A URI the readers refuse (resolve_uri) names no file they read.
        auto name = [&](const std::string &u) {
            std::string file;
            try {
                file = resolve_uri(u, dir, "");
            } catch (const Failure &) {
                return;
            }
            if (!file.empty()) fn(user, file.c_str());
        };
        for (const char *k : {"buffers", "images"}) {
            if (!j.contains(k) || !j[k].is_array()) continue;
            for (const json &o : j[k]) {
                if (!o.is_object() || !o.contains("uri") || !o["uri"].is_string()) continue;
                name(o["uri"].get<std::string>());
            }
        }
        if (j.contains("extensions") && j["extensions"].is_object() && j["extensions"].contains(kExt)) {
            const json &e = j["extensions"][kExt];
            if (e.is_object() && e.contains("uri") && e["uri"].is_string()) name(e["uri"].get<std::string>());
        }
        return RADM_OK;
    });
}
