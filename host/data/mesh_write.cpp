// write_mesh: OBJ (ascii), STL (binary), PLY (binary little endian, float32 xyz, list uchar int).
// Floats are written so they read back bit-identical (shortest round-trip text for OBJ).
#include <bit>
#include <charconv>
#include <cmath>
#include <cstring>
#include <string>

#include <Eigen/Geometry>

#include "data/errors.hpp"
#include "data/file_util.hpp"
#include "data/mesh_io.hpp"

namespace cadmate {
namespace {

void put_u32(std::string& out, uint32_t v) {
    for (int k = 0; k < 4; ++k) out += char((v >> (8 * k)) & 0xff);
}
void put_f32(std::string& out, float f) { put_u32(out, std::bit_cast<uint32_t>(f)); }

void append_float_text(std::string& out, float f) {
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, f);
    out.append(buf, r.ptr);
}

void check_mesh(const std::string& path, const Mesh& m) {
    for (size_t i = 0; i < m.vertices.size(); ++i)
        if (!m.vertices[i].allFinite()) throw DataError(path, "vertex " + std::to_string(i), "coordinate is not finite");
    for (size_t t = 0; t < m.triangles.size(); ++t)
        for (const uint32_t v : m.triangles[t])
            if (v >= m.vertices.size())
                throw DataError(path, "triangle " + std::to_string(t),
                                "vertex index " + std::to_string(v) + " out of range (" +
                                    std::to_string(m.vertices.size()) + " vertices)");
}

std::string obj_bytes(const Mesh& m) {
    std::string out = "# cadmate mesh\n";
    out.reserve(m.vertices.size() * 40 + m.triangles.size() * 24);
    for (const auto& v : m.vertices) {
        out += "v ";
        append_float_text(out, v.x());
        out += ' ';
        append_float_text(out, v.y());
        out += ' ';
        append_float_text(out, v.z());
        out += '\n';
    }
    for (const auto& t : m.triangles)
        out += "f " + std::to_string(t[0] + 1) + ' ' + std::to_string(t[1] + 1) + ' ' + std::to_string(t[2] + 1) + '\n';
    return out;
}

std::string stl_bytes(const Mesh& m) {
    std::string out(80, '\0');
    const char* title = "cadmate binary STL";  // not "solid...", so no reader takes it for ascii
    std::memcpy(out.data(), title, std::strlen(title));
    out.reserve(84 + 50 * m.triangles.size());
    put_u32(out, uint32_t(m.triangles.size()));
    for (const auto& t : m.triangles) {
        const Eigen::Vector3d a = m.vertices[t[0]].cast<double>(), b = m.vertices[t[1]].cast<double>(),
                              c = m.vertices[t[2]].cast<double>();
        Eigen::Vector3d n = (b - a).cross(c - a);
        const double len = n.norm();
        n = len > 0 ? Eigen::Vector3d(n / len) : Eigen::Vector3d::Zero();
        for (int k = 0; k < 3; ++k) put_f32(out, float(n[k]));
        for (const uint32_t v : t)
            for (int k = 0; k < 3; ++k) put_f32(out, m.vertices[v][k]);
        out += '\0';
        out += '\0';
    }
    return out;
}

std::string ply_bytes(const Mesh& m) {
    std::string out = "ply\nformat binary_little_endian 1.0\ncomment cadmate mesh\nelement vertex " +
                      std::to_string(m.vertices.size()) + "\nproperty float x\nproperty float y\nproperty float z\n" +
                      "element face " + std::to_string(m.triangles.size()) +
                      "\nproperty list uchar int vertex_indices\nend_header\n";
    out.reserve(out.size() + 12 * m.vertices.size() + 13 * m.triangles.size());
    for (const auto& v : m.vertices)
        for (int k = 0; k < 3; ++k) put_f32(out, v[k]);
    for (const auto& t : m.triangles) {
        out += char(3);
        for (const uint32_t v : t) put_u32(out, v);
    }
    return out;
}

}  // namespace

void write_mesh(const std::string& path, const Mesh& mesh) {
    const MeshFormat fmt = mesh_format_from_path(path);
    check_mesh(path, mesh);
    if (fmt == MeshFormat::Stl && mesh.triangles.size() > 0xffffffffu)
        throw DataError(path, "", "too many triangles for binary STL");
    if (fmt == MeshFormat::Ply && mesh.vertices.size() > 0x7fffffffu)
        throw DataError(path, "", "too many vertices for PLY int indices");
    switch (fmt) {
        case MeshFormat::Obj: detail::write_file(path, obj_bytes(mesh)); break;
        case MeshFormat::Stl: detail::write_file(path, stl_bytes(mesh)); break;
        case MeshFormat::Ply: detail::write_file(path, ply_bytes(mesh)); break;
    }
}

}  // namespace cadmate
