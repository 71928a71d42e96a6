// Pieces every mesh reader shares: a triangle collector (fan triangulation, degenerate
// count, finite checks), a whitespace tokenizer that knows its line, strict number parsing
// and a bounds-checked byte cursor. Internal to host/data.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>

#include "core/mesh.hpp"
#include "data/errors.hpp"
#include "data/mesh_io.hpp"

namespace cadmate::detail {

inline std::string line_where(size_t line) { return "line " + std::to_string(line); }

// Short printable form of a token for messages (hostile files may hold binary garbage).
std::string quote_token(std::string_view tok);

// The message part of a DataError's what(), without "<file>: <where>: ".
std::string error_message(const DataError& e);

// Strict numbers: the whole token must parse. A leading '+' is accepted (OBJ writers emit it).
std::optional<double> parse_double(std::string_view tok);
// Mesh coordinates are stored as float: reading the text straight to float rounds once, so
// text written as the shortest round-trip form of a float reads back bit-identical.
std::optional<float> parse_float(std::string_view tok);
std::optional<int64_t> parse_int(std::string_view tok);

// Collects vertices and polygons; polygons are fan-triangulated (0, k, k+1) and triangles
// with a repeated index are dropped and counted. Callers check indices before adding.
class MeshBuilder {
public:
    explicit MeshBuilder(const std::string& file) : file_(file) {}

    // Throws DataError(file, where(), ...) when a coordinate is not finite as a float; the
    // location is only formatted then (it costs more than the vertex).
    template <typename Where>
    void add_vertex(double x, double y, double z, Where&& where) {
        const float fx = static_cast<float>(x), fy = static_cast<float>(y), fz = static_cast<float>(z);
        if (!finite3(fx, fy, fz)) [[unlikely]]
            bad_vertex(x, y, z, where());
        mesh_.vertices.emplace_back(fx, fy, fz);
    }
    void add_vertex_unchecked(float x, float y, float z) { mesh_.vertices.emplace_back(x, y, z); }
    void add_polygon(const uint32_t* idx, size_t n);
    void add_triangle(uint32_t a, uint32_t b, uint32_t c);

    Mesh& mesh() { return mesh_; }
    size_t degenerate() const { return degenerate_; }
    void count_degenerate(size_t n) { degenerate_ += n; }

    // Checks the mesh has triangles, fills `info`, hands the mesh over.
    Mesh finish(MeshLoadInfo* info);

private:
    static bool finite3(float x, float y, float z);
    [[noreturn]] void bad_vertex(double x, double y, double z, const std::string& where) const;

    const std::string& file_;
    Mesh mesh_;
    size_t degenerate_ = 0;
};

// Whitespace-separated tokens of a text body; line() is the line of the last token returned.
class TextTokens {
public:
    TextTokens(std::string_view text, size_t first_line) : s_(text), line_(first_line), next_line_(first_line) {}
    // False at the end of the text.
    bool next(std::string_view& tok);
    // Skips the rest of the current line (after the last token returned).
    void skip_line();
    size_t line() const { return line_; }
    size_t offset() const { return pos_; }

private:
    std::string_view s_;
    size_t pos_ = 0;
    size_t line_;       // line of the last token
    size_t next_line_;  // line at pos_
};

// Bounds-checked reads from a byte buffer; the caller reports errors with offset().
class ByteCursor {
public:
    explicit ByteCursor(std::string_view bytes, size_t start = 0) : b_(bytes), pos_(start) {}
    size_t offset() const { return pos_; }
    size_t remaining() const { return pos_ <= b_.size() ? b_.size() - pos_ : 0; }
    bool has(size_t n) const { return remaining() >= n; }
    const unsigned char* take(size_t n) {  // caller checked has(n)
        const auto* p = reinterpret_cast<const unsigned char*>(b_.data()) + pos_;
        pos_ += n;
        return p;
    }

private:
    std::string_view b_;
    size_t pos_;
};

inline uint32_t load_u32_le(const unsigned char* p) {
    return uint32_t(p[0]) | (uint32_t(p[1]) << 8) | (uint32_t(p[2]) << 16) | (uint32_t(p[3]) << 24);
}
float load_f32_le(const unsigned char* p);

}  // namespace cadmate::detail
