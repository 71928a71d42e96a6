// Wavefront OBJ through tinyobjloader: faces of any size (up to 255 corners, tinyobjloader's
// limit) are fan-triangulated here, after their indices were checked, rather than by
// tinyobjloader (which splits quads by the shorter diagonal and silently skips faces with
// bad indices). Materials, normals and texture coordinates are ignored.
#pragma once

#include <string>
#include <string_view>

#include "core/mesh.hpp"
#include "data/mesh_io.hpp"

namespace cadmate::detail {

Mesh parse_obj(std::string_view bytes, const std::string& file, MeshLoadInfo* info);

}  // namespace cadmate::detail
