#include "data/stl_reader.hpp"

#include <bit>
#include <cmath>
#include <cstring>
#include <unordered_map>

#include "data/mesh_parse_util.hpp"

namespace cadmate::detail {
namespace {

constexpr size_t kHeaderBytes = 84;   // 80 header + uint32 count
constexpr size_t kTriangleBytes = 50; // normal, 3 corners, uint16 attribute

// Merges corners with bit-identical coordinates (after folding -0 into +0) in first-seen order.
class VertexWelder {
public:
    explicit VertexWelder(MeshBuilder& mb) : mb_(mb) {}
    void reserve(size_t n) { map_.reserve(n); }
    uint32_t add(float x, float y, float z) {
        const Key k{bits(x), bits(y), bits(z)};
        const auto [it, inserted] = map_.try_emplace(k, uint32_t(mb_.mesh().vertices.size()));
        if (inserted) mb_.add_vertex_unchecked(x, y, z);
        else ++welded_;
        return it->second;
    }
    size_t welded() const { return welded_; }

private:
    struct Key {
        uint32_t x, y, z;
        bool operator==(const Key&) const = default;
    };
    struct KeyHash {
        size_t operator()(const Key& k) const {
            uint64_t h = k.x * 0x9E3779B97F4A7C15ull;
            h ^= (h >> 29) + k.y * 0xBF58476D1CE4E5B9ull;
            h ^= (h >> 31) + k.z * 0x94D049BB133111EBull;
            return size_t(h ^ (h >> 32));
        }
    };
    static uint32_t bits(float v) { return std::bit_cast<uint32_t>(v == 0.0f ? 0.0f : v); }

    MeshBuilder& mb_;
    std::unordered_map<Key, uint32_t, KeyHash> map_;
    size_t welded_ = 0;
};

Mesh parse_binary(std::string_view bytes, const std::string& file, uint32_t n, MeshLoadInfo* info) {
    MeshBuilder mb(file);
    VertexWelder weld(mb);
    // n is consistent with the file size here, so these reservations are bounded by it.
    mb.mesh().triangles.reserve(n);
    weld.reserve(size_t(n) / 2 + 1);
    const auto* p = reinterpret_cast<const unsigned char*>(bytes.data());
    for (uint32_t t = 0; t < n; ++t) {
        const size_t off = kHeaderBytes + size_t(t) * kTriangleBytes;
        uint32_t idx[3];
        for (int c = 0; c < 3; ++c) {
            const size_t at = off + 12 + 12 * size_t(c);
            const float x = load_f32_le(p + at), y = load_f32_le(p + at + 4), z = load_f32_le(p + at + 8);
            if (!std::isfinite(x) || !std::isfinite(y) || !std::isfinite(z)) {
                throw DataError(file, "triangle " + std::to_string(t) + " (byte offset " + std::to_string(at) + ")",
                                "vertex coordinate is not finite");
            }
            idx[c] = weld.add(x, y, z);
        }
        mb.add_triangle(idx[0], idx[1], idx[2]);
    }
    if (info) info->welded_vertices += weld.welded();
    return mb.finish(info);
}

// solid <name> { facet normal a b c / outer loop / vertex x y z (3 or more) / endloop / endfacet }
// endsolid [name]; several solids in one file are merged.
Mesh parse_ascii(std::string_view bytes, const std::string& file, MeshLoadInfo* info) {
    MeshBuilder mb(file);
    VertexWelder weld(mb);
    TextTokens tt(bytes, 1);
    std::string_view tok;
    auto where = [&] { return line_where(tt.line()); };
    auto expect = [&](std::string_view word) {
        if (!tt.next(tok)) throw DataError(file, where(), "unexpected end of file, expected '" + std::string(word) + "'");
        if (tok != word)
            throw DataError(file, where(), "expected '" + std::string(word) + "', got " + quote_token(tok));
    };
    auto number = [&]() {
        if (!tt.next(tok)) throw DataError(file, where(), "unexpected end of file, expected a number");
        const auto v = parse_float(tok);
        if (!v) throw DataError(file, where(), "expected a number, got " + quote_token(tok));
        return *v;
    };

    if (!tt.next(tok) || tok != "solid") throw DataError(file, "line 1", "ascii STL must start with 'solid'");
    tt.skip_line();  // the solid's name
    std::vector<uint32_t> loop;
    bool in_solid = true;
    while (tt.next(tok)) {
        if (!in_solid) {
            if (tok != "solid") throw DataError(file, where(), "expected 'solid' or end of file, got " + quote_token(tok));
            tt.skip_line();
            in_solid = true;
            continue;
        }
        if (tok == "endsolid") {
            tt.skip_line();
            in_solid = false;
            continue;
        }
        if (tok != "facet")
            throw DataError(file, where(), "expected 'facet' or 'endsolid', got " + quote_token(tok));
        const size_t facet_line = tt.line();
        expect("normal");
        for (int k = 0; k < 3; ++k) number();  // recomputed from the winding, never trusted
        expect("outer");
        expect("loop");
        loop.clear();
        for (;;) {
            if (!tt.next(tok)) throw DataError(file, where(), "unexpected end of file inside a facet, expected 'endloop'");
            if (tok == "endloop") break;
            if (tok != "vertex") throw DataError(file, where(), "expected 'vertex' or 'endloop', got " + quote_token(tok));
            const size_t vline = tt.line();
            const float fx = number(), fy = number(), fz = number();
            if (!std::isfinite(fx) || !std::isfinite(fy) || !std::isfinite(fz))
                throw DataError(file, line_where(vline), "vertex coordinate is not a finite float");
            loop.push_back(weld.add(fx, fy, fz));
        }
        if (loop.size() < 3)
            throw DataError(file, line_where(facet_line),
                            "facet has " + std::to_string(loop.size()) + " vertices, needs at least 3");
        mb.add_polygon(loop.data(), loop.size());
        expect("endfacet");
    }
    if (in_solid) throw DataError(file, where(), "unexpected end of file, expected 'endsolid'");
    if (info) info->welded_vertices += weld.welded();
    return mb.finish(info);
}

bool starts_with_solid(std::string_view bytes) {
    size_t i = 0;
    while (i < bytes.size() && (bytes[i] == ' ' || bytes[i] == '\t' || bytes[i] == '\r' || bytes[i] == '\n')) ++i;
    return bytes.substr(i, 5) == "solid";
}

}  // namespace

Mesh parse_stl(std::string_view bytes, const std::string& file, MeshLoadInfo* info) {
    if (bytes.size() >= kHeaderBytes) {
        const uint32_t n = load_u32_le(reinterpret_cast<const unsigned char*>(bytes.data()) + 80);
        const uint64_t expected = kHeaderBytes + uint64_t(n) * kTriangleBytes;
        if (expected == bytes.size()) return parse_binary(bytes, file, n, info);
        if (!starts_with_solid(bytes)) {
            throw DataError(file, "byte offset 80",
                            "not an ascii STL (no leading 'solid') and not a binary STL: the triangle count " +
                                std::to_string(n) + " needs " + std::to_string(expected) +
                                " bytes, the file has " + std::to_string(bytes.size()));
        }
        try {
            return parse_ascii(bytes, file, info);
        } catch (const DataError& e) {
            // Likely a truncated binary file whose header happens to start with "solid".
            throw DataError(file, e.where(),
                            error_message(e) + " (read as ascii STL; as binary STL the triangle count " + std::to_string(n) +
                                " at byte offset 80 needs " + std::to_string(expected) + " bytes, the file has " +
                                std::to_string(bytes.size()) + ")");
        }
    }
    if (!starts_with_solid(bytes))
        throw DataError(file, "byte offset 0",
                        "too short for a binary STL (" + std::to_string(bytes.size()) +
                            " bytes, the header alone is 84) and not an ascii STL (no leading 'solid')");
    return parse_ascii(bytes, file, info);
}

}  // namespace cadmate::detail
