// STL, ascii and binary. Binary is recognised by its size (84 + 50 * n with n the count at
// byte 80), not by a leading "solid", which many binary exporters also write. Identical
// corners are welded into shared vertices so edge topology (open edges) means something.
#pragma once

#include <string>
#include <string_view>

#include "core/mesh.hpp"
#include "data/mesh_io.hpp"

namespace cadmate::detail {

Mesh parse_stl(std::string_view bytes, const std::string& file, MeshLoadInfo* info);

}  // namespace cadmate::detail
