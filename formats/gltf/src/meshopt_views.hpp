// Private to formats/gltf: EXT_meshopt_compression (and KHR_meshopt_compression)
// around tinygltf, which knows neither. Before tinygltf parses the JSON, the
// fallback buffers (no data of their own) become one-byte placeholders, so
// tinygltf neither fails on them nor reads a fallback file; after it loaded
// the buffers, every compressed bufferView is decoded (meshopt_decode.c)
// into a buffer of its own and pointed there, before any accessor is read.
// C++ only; nothing here crosses the extern "C" headers.
#ifndef RADM_MESHOPT_VIEWS_HPP
#define RADM_MESHOPT_VIEWS_HPP

#include <nlohmann/json.hpp>
#include <tiny_gltf.h>

#include <cstdint>
#include <string>
#include <vector>

namespace radm_gltf {

struct MeshoptViews {
    std::vector<std::string> ext; // per bufferView: the extension that compresses it, "" when none
};

// Checks the fallback rules (only compressed bufferViews use a fallback
// buffer; no extension object takes its data from one; no image lies in a
// compressed bufferView) and replaces each fallback buffer of j with a
// one-byte data: buffer. binary: j is a GLB's JSON (its buffer 0 without a
// uri is the BIN chunk). Throws a Failure naming the place.
void meshopt_prepare(nlohmann::ordered_json &j, bool binary, MeshoptViews &m);

// Decodes every compressed bufferView of model (parsed from j as
// meshopt_prepare left it) into a new buffer: count x byteStride bytes,
// byteOffset 0. Refused before any allocation: a count over max_vertices
// (ATTRIBUTES) or 3 x max_triangles (TRIANGLES, INDICES), a stream too short
// for its count, more than max_bytes decoded in all.
void meshopt_decode(const nlohmann::ordered_json &j, tinygltf::Model &model, const MeshoptViews &m,
                    uint64_t max_vertices, uint64_t max_triangles, uint64_t max_bytes);

} // namespace radm_gltf

#endif
