// Mesh files: OBJ (tinyobjloader), STL ascii and binary, PLY ascii and binary
// (little and big endian). Polygons are fan-triangulated on load. Errors throw
// DataError naming the file and the line (text formats) or byte offset/element (binary).
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

#include "core/mesh.hpp"

namespace cadmate {

enum class MeshFormat { Obj, Stl, Ply };

// What a load did besides returning the mesh, for the caller's warnings.
struct MeshLoadInfo {
    size_t degenerate_dropped = 0;      // triangles with a repeated vertex index (or faces of < 3
                                        // vertices), dropped
    size_t welded_vertices = 0;         // STL: corner copies merged into shared vertices
    std::vector<std::string> warnings;  // reader notes that lose nothing (e.g. OBJ material lines)
};

// Format from the file extension (case-insensitive .obj/.stl/.ply); throws DataError otherwise.
MeshFormat mesh_format_from_path(const std::string& path);

Mesh load_mesh(const std::string& path);
Mesh load_mesh(const std::string& path, MeshLoadInfo* info);

// Parses a whole file's bytes (what load_mesh does after reading the file); errors name
// `name_for_errors`. Every returned triangle index is < vertices.size() and the mesh has at
// least one triangle.
Mesh parse_mesh_bytes(std::string_view bytes, MeshFormat fmt, const std::string& name_for_errors,
                      MeshLoadInfo* info = nullptr);

// Writes by extension: .obj (ascii), .stl (binary), .ply (binary little endian,
// float32 x/y/z, list uchar int). Throws DataError when the file cannot be written.
void write_mesh(const std::string& path, const Mesh& mesh);

}  // namespace cadmate
