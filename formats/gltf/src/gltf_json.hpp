// Private to formats/gltf: the JSON side shared by the importer and the
// writer (file reading, .glb chunks, the core-schema type checks). C++ only;
// nothing here crosses the extern "C" headers.
#ifndef RADM_GLTF_JSON_HPP
#define RADM_GLTF_JSON_HPP

#include <nlohmann/json.hpp>

#include <functional>
#include <string>
#include <vector>

#include "radm/result.h"

namespace radm_gltf {

// Thrown inside the shim, turned into a radm_error at each entry point.
struct Failure {
    radm_result code;
    std::string where, message;
};

[[noreturn]] void fail(radm_result code, const std::string &where, const char *fmt, ...)
#if defined(__GNUC__)
    __attribute__((format(printf, 3, 4)))
#endif
    ;

struct Document {
    bool binary = false;
    nlohmann::ordered_json json;
    bool has_bin = false;
    std::vector<unsigned char> bin;  // the GLB BIN chunk, when there is one
};

// Reads a .gltf or .glb (by its magic, not its name) and parses the JSON.
void read_document(const char *path, Document &doc);

// The file a buffer, image or .radm URI names, for a glTF in folder dir
// (docs/CLI.md, "URIs"): "" for a data: URI; otherwise the URI must be a
// relative path (no scheme, not absolute, no NUL once percent-decoded) that
// stays in the root (radm_gltf_limits.root, else dir) lexically and through
// symbolic links. Throws a Failure naming where otherwise.
std::string resolve_uri(const std::string &uri, const std::string &dir, const std::string &where);

// The files the buffers and images name (resolve_uri against dir): a URI
// that leaves the root, a name that is a folder or not a regular file, and a
// buffer file whose size is not its byteLength (exactly, as tinygltf reads it)
// are refused before anything reads them (a folder made tinygltf ask for
// 2^63 bytes). A missing file is left to the importer's message.
void check_file_uris(const nlohmann::ordered_json &j, const std::string &dir);

// The glTF 2.0 core schema's type rules (types, index ranges, required
// properties) for the properties the pipeline reads; each problem goes to
// report with a JSON pointer.
using Report = std::function<void(const std::string &where, const std::string &message)>;
void check_schema(const nlohmann::ordered_json &j, const Report &report);

// A GLB container around json_text and, when bin is not null, a BIN chunk.
std::vector<unsigned char> glb_bytes(const std::string &json_text, const std::vector<unsigned char> *bin);

}  // namespace radm_gltf

#endif
