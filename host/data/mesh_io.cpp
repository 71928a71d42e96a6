#include "data/mesh_io.hpp"

#include <algorithm>
#include <cctype>
#include <filesystem>

#include "data/errors.hpp"
#include "data/file_util.hpp"
#include "data/obj_reader.hpp"
#include "data/ply_reader.hpp"
#include "data/stl_reader.hpp"

namespace cadmate {

MeshFormat mesh_format_from_path(const std::string& path) {
    std::string ext = std::filesystem::path(path).extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    if (ext == ".obj") return MeshFormat::Obj;
    if (ext == ".stl") return MeshFormat::Stl;
    if (ext == ".ply") return MeshFormat::Ply;
    throw DataError(path, "", "unknown mesh format " + (ext.empty() ? std::string("(no extension)") : "'" + ext + "'") +
                                  ": expected .obj, .stl or .ply");
}

Mesh parse_mesh_bytes(std::string_view bytes, MeshFormat fmt, const std::string& name_for_errors, MeshLoadInfo* info) {
    switch (fmt) {
        case MeshFormat::Obj: return detail::parse_obj(bytes, name_for_errors, info);
        case MeshFormat::Stl: return detail::parse_stl(bytes, name_for_errors, info);
        case MeshFormat::Ply: return detail::parse_ply(bytes, name_for_errors, info);
    }
    throw DataError(name_for_errors, "", "unknown mesh format");
}

Mesh load_mesh(const std::string& path, MeshLoadInfo* info) {
    const MeshFormat fmt = mesh_format_from_path(path);
    const std::string bytes = detail::read_file(path);
    return parse_mesh_bytes(bytes, fmt, path, info);
}

Mesh load_mesh(const std::string& path) { return load_mesh(path, nullptr); }

}  // namespace cadmate
