// PLY, ascii and binary (little and big endian). Reads element "vertex" (x, y, z of any
// numeric type; other properties skipped) and element "face" (a list property named
// vertex_indices or vertex_index, integer count and item types; polygons fan-triangulated).
// Other elements are skipped. Counts in the header are checked against the bytes that follow
// before anything is reserved.
#pragma once

#include <string>
#include <string_view>

#include "core/mesh.hpp"
#include "data/mesh_io.hpp"

namespace cadmate::detail {

Mesh parse_ply(std::string_view bytes, const std::string& file, MeshLoadInfo* info);

}  // namespace cadmate::detail
