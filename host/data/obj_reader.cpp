#include "data/obj_reader.hpp"

#include <regex>
#include <sstream>
#include <tiny_obj_loader.h>

#include "data/errors.hpp"
#include "data/mesh_parse_util.hpp"

namespace cadmate::detail {
namespace {

constexpr size_t kMaxFaceCorners = 255;  // tinyobjloader stores corner counts as unsigned char

bool is_space(char c) { return c == ' ' || c == '\t'; }  // tinyobjloader's IS_SPACE

std::vector<std::string_view> words(std::string_view s) {
    std::vector<std::string_view> out;
    size_t i = 0;
    while (i < s.size()) {
        while (i < s.size() && is_space(s[i])) ++i;
        const size_t b = i;
        while (i < s.size() && !is_space(s[i])) ++i;
        if (i > b) out.push_back(s.substr(b, i - b));
    }
    return out;
}

// A pass over the lines exactly as tinyobjloader splits them ('\n', '\r' or "\r\n"; a NUL
// ends the line's text). It reads the vertex coordinates itself, because tinyobjloader's
// number parser is not correctly rounded (a written float would not always read back
// bit-identical) and turns an unparsable coordinate into 0 without a word; it records the
// line of every face so index errors can name it; and it passes tinyobjloader only the
// lines that matter here (v, vt, vn, f), one output line per input line so tinyobjloader's
// line numbers stay right. Dropping the rest keeps tinyobjloader's extensions out of reach:
// a 20-byte "t" (tag) line makes it allocate several hundred kilobytes, copied per group.
struct Prescan {
    std::vector<size_t> face_lines;  // faces tinyobjloader keeps (>= 3 corners), in file order
    size_t short_faces = 0;          // faces with < 3 corners, which tinyobjloader drops
    std::string filtered;            // the text handed to tinyobjloader
};

Prescan prescan(std::string_view bytes, const std::string& file, MeshBuilder& mb) {
    Prescan ps;
    ps.filtered.reserve(bytes.size() + 1);
    size_t pos = 0, line_no = 0;
    while (pos < bytes.size()) {
        size_t end = pos;
        while (end < bytes.size() && bytes[end] != '\n' && bytes[end] != '\r') ++end;
        std::string_view line = bytes.substr(pos, end - pos);
        pos = end;
        if (pos < bytes.size()) {
            if (bytes[pos] == '\r' && pos + 1 < bytes.size() && bytes[pos + 1] == '\n') ++pos;
            ++pos;
        }
        ++line_no;
        if (const size_t nul = line.find('\0'); nul != std::string_view::npos) line = line.substr(0, nul);
        size_t i = 0;
        while (i < line.size() && is_space(line[i])) ++i;
        line.remove_prefix(i);
        const bool keyword1 = line.size() >= 2 && is_space(line[1]);
        const bool keyword2 = line.size() >= 3 && line[0] == 'v' && (line[1] == 't' || line[1] == 'n') && is_space(line[2]);
        if (keyword1 && line[0] == 'v') {
            const auto w = words(line.substr(2));
            if (w.size() < 3)
                throw DataError(file, line_where(line_no), "vertex needs 3 coordinates, got " + std::to_string(w.size()));
            double xyz[3];
            for (int k = 0; k < 3; ++k) {
                const auto v = parse_float(w[k]);
                if (!v) throw DataError(file, line_where(line_no), "expected a number, got " + quote_token(w[k]));
                xyz[k] = *v;
            }
            mb.add_vertex(xyz[0], xyz[1], xyz[2], [&] { return line_where(line_no); });
            ps.filtered += "v 0 0 0";  // only counted by tinyobjloader (for relative indices)
        } else if (keyword1 && line[0] == 'f') {
            const size_t n = words(line.substr(2)).size();
            if (n > kMaxFaceCorners)
                throw DataError(file, line_where(line_no),
                                "face has " + std::to_string(n) + " corners, at most " +
                                    std::to_string(kMaxFaceCorners) + " are supported");
            if (n >= 3) ps.face_lines.push_back(line_no);
            else ++ps.short_faces;
            ps.filtered += line;
        } else if (keyword2) {
            ps.filtered += line;  // counted for v/vt/vn index resolution
        }
        ps.filtered += '\n';
    }
    return ps;
}

// tinyobjloader's messages end lines with '\n' and say "line N" somewhere; split them up.
std::vector<std::string> message_lines(const std::string& text) {
    std::vector<std::string> out;
    std::istringstream in(text);
    std::string l;
    while (std::getline(in, l)) {
        while (!l.empty() && (l.back() == '\r' || l.back() == ' ' || l.back() == '.')) l.pop_back();
        if (!l.empty() && l != ".") out.push_back(l);
    }
    return out;
}

std::string where_from_message(const std::string& msg) {
    static const std::regex line_re("line:? ([0-9]+)");
    std::smatch m;
    return std::regex_search(msg, m, line_re) ? "line " + m[1].str() : std::string();
}

}  // namespace

Mesh parse_obj(std::string_view bytes, const std::string& file, MeshLoadInfo* info) {
    MeshBuilder mb(file);
    const Prescan ps = prescan(bytes, file, mb);
    const size_t nverts = mb.mesh().vertices.size();

    tinyobj::attrib_t attrib;
    std::vector<tinyobj::shape_t> shapes;
    std::vector<tinyobj::material_t> materials;
    std::string warn, err;
    std::istringstream in(ps.filtered);
    // No material reader: mtllib lines are ignored, nothing beside the mesh is opened.
    const bool ok = tinyobj::LoadObj(&attrib, &shapes, &materials, &warn, &err, &in, nullptr,
                                     /*triangulate=*/false, /*default_vcols_fallback=*/false);
    if (!ok || !err.empty()) {
        const auto lines = message_lines(err);
        const std::string msg = lines.empty() ? "tinyobjloader could not parse the file" : lines.front();
        throw DataError(file, where_from_message(msg), msg);
    }
    if (attrib.vertices.size() != 3 * nverts)
        throw DataError(file, "", "tinyobjloader read " + std::to_string(attrib.vertices.size() / 3) +
                                      " vertices where the file has " + std::to_string(nverts) + " 'v' lines");

    size_t total_faces = 0;
    for (const auto& s : shapes) {
        size_t corners = 0;
        for (const unsigned char n : s.mesh.num_face_vertices) corners += n;
        if (corners != s.mesh.indices.size())
            throw DataError(file, "", "tinyobjloader returned inconsistent face data");
        total_faces += s.mesh.num_face_vertices.size();
    }
    // Faces map one to one onto the prescanned face lines (tinyobjloader sees no groups or
    // materials, so all faces come in one shape, in file order); should it ever see the file
    // differently, errors name the face number instead of the line.
    const bool lines_known = total_faces == ps.face_lines.size();

    std::vector<uint32_t> poly;
    size_t face = 0;
    for (const auto& s : shapes) {
        size_t at = 0;
        for (const unsigned char n : s.mesh.num_face_vertices) {
            poly.resize(n);
            for (size_t k = 0; k < n; ++k) {
                const int v = s.mesh.indices[at + k].vertex_index;
                if (v < 0 || size_t(v) >= nverts) {
                    throw DataError(file, lines_known ? line_where(ps.face_lines[face]) : "face " + std::to_string(face + 1),
                                    "vertex index out of range: corner " + std::to_string(k + 1) + " resolves to vertex " +
                                        std::to_string(int64_t(v) + 1) + " (1-based) of " + std::to_string(nverts));
                }
                poly[k] = uint32_t(v);
            }
            mb.add_polygon(poly.data(), n);
            at += n;
            ++face;
        }
    }
    mb.count_degenerate(ps.short_faces);
    if (info) {
        for (auto& l : message_lines(warn)) {
            // Geometry problems are handled above (errors or the degenerate count).
            if (l.rfind("Degenerated face", 0) == 0 || l.rfind("Vertex indices out of bounds", 0) == 0) continue;
            info->warnings.push_back(file + ": " + l);
        }
    }
    return mb.finish(info);
}

}  // namespace cadmate::detail
