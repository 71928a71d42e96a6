#include "data/ply_reader.hpp"

#include <bit>
#include <cstring>
#include <limits>

#include "data/errors.hpp"
#include "data/mesh_parse_util.hpp"
#include "data/ply_header.hpp"

namespace cadmate::detail {
namespace {

// What the reader does with one property of an element.
enum class Role : uint8_t { Skip, X, Y, Z, FaceIndices };

struct Plan {
    const PlyElement* elem;
    std::vector<Role> roles;  // one per property
    bool is_vertex = false, is_face = false;
};

// Which element/property is what; everything missing is a header error.
std::vector<Plan> make_plans(const PlyHeader& h, const std::string& file, uint64_t& vertex_count) {
    std::vector<Plan> plans;
    bool have_vertex = false, have_face = false;
    for (const auto& e : h.elements) {
        Plan p{&e, std::vector<Role>(e.props.size(), Role::Skip)};
        const std::string where = line_where(e.line);
        if (e.name == "vertex") {
            p.is_vertex = have_vertex = true;
            int found = 0;
            for (size_t i = 0; i < e.props.size(); ++i) {
                const auto& pr = e.props[i];
                const Role r = pr.name == "x" ? Role::X : pr.name == "y" ? Role::Y : pr.name == "z" ? Role::Z : Role::Skip;
                if (r == Role::Skip) continue;
                if (pr.is_list) throw DataError(file, where, "vertex property " + pr.name + " must be a scalar, not a list");
                p.roles[i] = r;
                ++found;
            }
            if (found != 3) throw DataError(file, where, "element vertex needs properties x, y and z");
            if (e.count > std::numeric_limits<uint32_t>::max())
                throw DataError(file, where, "too many vertices for 32-bit indices: " + std::to_string(e.count));
            vertex_count = e.count;
        } else if (e.name == "face") {
            p.is_face = have_face = true;
            bool found = false;
            for (size_t i = 0; i < e.props.size(); ++i) {
                const auto& pr = e.props[i];
                if (pr.name != "vertex_indices" && pr.name != "vertex_index") continue;
                if (found) throw DataError(file, where, "element face has both vertex_indices and vertex_index");
                if (!pr.is_list) throw DataError(file, where, "face property " + pr.name + " must be a list");
                if (!ply_type_is_integer(pr.type))
                    throw DataError(file, where, std::string("face indices must have an integer type, got ") + ply_type_name(pr.type));
                p.roles[i] = Role::FaceIndices;
                found = true;
            }
            if (!found) throw DataError(file, where, "element face needs a list property vertex_indices (or vertex_index)");
        }
        plans.push_back(std::move(p));
    }
    if (!have_vertex) throw DataError(file, "", "PLY header has no element vertex");
    if (!have_face) throw DataError(file, "", "PLY header has no element face");
    return plans;
}

std::string instance_name(const PlyElement& e, uint64_t i) { return e.name + " " + std::to_string(i); }

// ---- binary ------------------------------------------------------------------------------

template <typename T>
T load_raw(const unsigned char* p, bool big_endian) {
    using U = std::conditional_t<sizeof(T) == 1, uint8_t,
              std::conditional_t<sizeof(T) == 2, uint16_t, std::conditional_t<sizeof(T) == 4, uint32_t, uint64_t>>>;
    U u = 0;
    if (big_endian) {
        for (size_t k = 0; k < sizeof(T); ++k) u = U((u << 8) | p[k]);
    } else {
        for (size_t k = sizeof(T); k-- > 0;) u = U((u << 8) | p[k]);
    }
    return std::bit_cast<T>(u);
}

// Every PLY value fits a double exactly except (u)int64, which PLY does not have.
double load_value(const unsigned char* p, PlyType t, bool be) {
    switch (t) {
        case PlyType::I8: return load_raw<int8_t>(p, be);
        case PlyType::U8: return load_raw<uint8_t>(p, be);
        case PlyType::I16: return load_raw<int16_t>(p, be);
        case PlyType::U16: return load_raw<uint16_t>(p, be);
        case PlyType::I32: return load_raw<int32_t>(p, be);
        case PlyType::U32: return load_raw<uint32_t>(p, be);
        case PlyType::F32: return load_raw<float>(p, be);
        case PlyType::F64: return load_raw<double>(p, be);
    }
    return 0;
}

int64_t load_int(const unsigned char* p, PlyType t, bool be) {
    switch (t) {
        case PlyType::I8: return load_raw<int8_t>(p, be);
        case PlyType::U8: return load_raw<uint8_t>(p, be);
        case PlyType::I16: return load_raw<int16_t>(p, be);
        case PlyType::U16: return load_raw<uint16_t>(p, be);
        case PlyType::I32: return load_raw<int32_t>(p, be);
        case PlyType::U32: return load_raw<uint32_t>(p, be);
        default: return 0;  // header parsing allows only integer types here
    }
}

class BinaryBody {
public:
    BinaryBody(std::string_view bytes, const PlyHeader& h, const std::string& file, MeshBuilder& mb, uint64_t nverts)
        : cur_(bytes, h.body_offset), be_(h.encoding == PlyEncoding::BinaryBigEndian), file_(file), mb_(mb), nverts_(nverts) {}

    void read(const Plan& plan) {
        const PlyElement& e = *plan.elem;
        size_t min_size = 0;  // bytes of one instance with every list empty
        for (const auto& pr : e.props) min_size += pr.is_list ? ply_type_size(pr.count_type) : ply_type_size(pr.type);
        if (min_size == 0 || e.count == 0) return;  // an element without properties takes no bytes
        if (e.count > cur_.remaining() / min_size) {
            throw DataError(file_, "element " + e.name + " (byte offset " + std::to_string(cur_.offset()) + ")",
                            "header says " + std::to_string(e.count) + " " + e.name + " elements of at least " +
                                std::to_string(min_size) + " bytes, only " + std::to_string(cur_.remaining()) +
                                " bytes follow");
        }
        if (plan.is_vertex) mb_.mesh().vertices.reserve(size_t(e.count));
        if (plan.is_face) mb_.mesh().triangles.reserve(size_t(e.count));
        if (plan.is_vertex && is_plain_float_xyz(plan)) return read_plain_vertices(e);
        if (plan.is_face && is_plain_face_list(plan)) return read_plain_faces(e);
        for (uint64_t i = 0; i < e.count; ++i) {
            double xyz[3] = {0, 0, 0};
            const size_t start = cur_.offset();
            for (size_t k = 0; k < e.props.size(); ++k) {
                const PlyProperty& pr = e.props[k];
                if (!pr.is_list) {
                    const size_t sz = ply_type_size(pr.type);
                    if (!cur_.has(sz)) truncated(e, i);
                    const unsigned char* p = cur_.take(sz);
                    const Role r = plan.roles[k];
                    if (r == Role::X || r == Role::Y || r == Role::Z) xyz[int(r) - int(Role::X)] = load_value(p, pr.type, be_);
                    continue;
                }
                const size_t csz = ply_type_size(pr.count_type);
                if (!cur_.has(csz)) truncated(e, i);
                const size_t count_at = cur_.offset();
                const int64_t n = load_int(cur_.take(csz), pr.count_type, be_);
                const size_t isz = ply_type_size(pr.type);
                if (n < 0) fail(e, i, count_at, "negative list length " + std::to_string(n));
                if (uint64_t(n) > cur_.remaining() / isz)
                    fail(e, i, count_at, "list of " + std::to_string(n) + " items runs past the end of the file");
                const unsigned char* p = cur_.take(size_t(n) * isz);
                if (plan.roles[k] == Role::FaceIndices) add_face(e, i, count_at, p, size_t(n), pr.type);
            }
            if (plan.is_vertex) mb_.add_vertex(xyz[0], xyz[1], xyz[2], [&] { return where(e, i, start); });
        }
    }

    void finish() const {
        if (cur_.remaining() != 0)
            throw DataError(file_, "byte offset " + std::to_string(cur_.offset()),
                            std::to_string(cur_.remaining()) + " bytes after the last element (do the header counts match?)");
    }

private:
    // Fast paths for the layout the real data and write_mesh use (float x, y, z only; a single
    // list uchar int/uint): same checks, without the per-property dispatch.
    static bool is_plain_float_xyz(const Plan& p) {
        const auto& pr = p.elem->props;
        return pr.size() == 3 && p.roles[0] == Role::X && p.roles[1] == Role::Y && p.roles[2] == Role::Z &&
               pr[0].type == PlyType::F32 && pr[1].type == PlyType::F32 && pr[2].type == PlyType::F32;
    }
    static bool is_plain_face_list(const Plan& p) {
        const auto& pr = p.elem->props;
        return pr.size() == 1 && p.roles[0] == Role::FaceIndices && pr[0].count_type == PlyType::U8 &&
               (pr[0].type == PlyType::I32 || pr[0].type == PlyType::U32);
    }
    void read_plain_vertices(const PlyElement& e) {
        // e.count * 12 bytes are there: read() checked count against the remaining bytes.
        for (uint64_t i = 0; i < e.count; ++i) {
            const size_t start = cur_.offset();
            const unsigned char* p = cur_.take(12);
            mb_.add_vertex(load_raw<float>(p, be_), load_raw<float>(p + 4, be_), load_raw<float>(p + 8, be_),
                           [&] { return where(e, i, start); });
        }
    }
    void read_plain_faces(const PlyElement& e) {
        const bool is_signed = e.props[0].type == PlyType::I32;
        for (uint64_t i = 0; i < e.count; ++i) {
            if (!cur_.has(1)) truncated(e, i);
            const size_t count_at = cur_.offset();
            const size_t n = *cur_.take(1);
            if (!cur_.has(4 * n)) fail(e, i, count_at, "list of " + std::to_string(n) + " items runs past the end of the file");
            const unsigned char* p = cur_.take(4 * n);
            if (n != 3) {
                add_face(e, i, count_at, p, n, e.props[0].type);
                continue;
            }
            uint32_t idx[3];
            for (int k = 0; k < 3; ++k) {
                const uint32_t u = load_raw<uint32_t>(p + 4 * k, be_);
                // read as uint32: a negative int32 shows up as >= 2^31
                if (u >= nverts_ || (is_signed && u > 0x7fffffffu)) {
                    const int64_t v = is_signed ? int64_t(int32_t(u)) : int64_t(u);
                    fail(e, i, count_at,
                         "vertex index " + std::to_string(v) + " out of range (" + std::to_string(nverts_) + " vertices)");
                }
                idx[k] = u;
            }
            mb_.add_triangle(idx[0], idx[1], idx[2]);
        }
    }

    std::string where(const PlyElement& e, uint64_t i, size_t off) const {
        return instance_name(e, i) + " (byte offset " + std::to_string(off) + ")";
    }
    [[noreturn]] void fail(const PlyElement& e, uint64_t i, size_t off, const std::string& msg) const {
        throw DataError(file_, where(e, i, off), msg);
    }
    [[noreturn]] void truncated(const PlyElement& e, uint64_t i) const {
        fail(e, i, cur_.offset(), "unexpected end of file (truncated?)");
    }
    void add_face(const PlyElement& e, uint64_t i, size_t off, const unsigned char* p, size_t n, PlyType t) {
        poly_.resize(n);
        const size_t isz = ply_type_size(t);
        for (size_t k = 0; k < n; ++k) {
            const int64_t v = load_int(p + k * isz, t, be_);
            if (v < 0 || uint64_t(v) >= nverts_)
                fail(e, i, off, "vertex index " + std::to_string(v) + " out of range (" + std::to_string(nverts_) + " vertices)");
            poly_[k] = uint32_t(v);
        }
        mb_.add_polygon(poly_.data(), n);
    }

    ByteCursor cur_;
    bool be_;
    const std::string& file_;
    MeshBuilder& mb_;
    uint64_t nverts_;
    std::vector<uint32_t> poly_;
};

// ---- ascii -------------------------------------------------------------------------------

class AsciiBody {
public:
    AsciiBody(std::string_view bytes, const PlyHeader& h, const std::string& file, MeshBuilder& mb, uint64_t nverts)
        : body_(bytes.substr(h.body_offset)), tt_(body_, h.body_line), file_(file), mb_(mb), nverts_(nverts) {}

    void read(const Plan& plan) {
        const PlyElement& e = *plan.elem;
        if (e.props.empty() || e.count == 0) return;
        // Each value is a token plus a separator: at least 2 bytes (the last one 1).
        const size_t remaining = body_.size() - tt_.offset();
        if (e.count > ((remaining + 1) / 2) / e.props.size()) {
            throw DataError(file_, line_where(e.line),
                            "header says " + std::to_string(e.count) + " " + e.name + " elements of " +
                                std::to_string(e.props.size()) + " values, but only " + std::to_string(remaining) +
                                " bytes follow the header");
        }
        if (plan.is_vertex) mb_.mesh().vertices.reserve(size_t(e.count));
        if (plan.is_face) mb_.mesh().triangles.reserve(size_t(e.count));
        for (uint64_t i = 0; i < e.count; ++i) {
            double xyz[3] = {0, 0, 0};
            for (size_t k = 0; k < e.props.size(); ++k) {
                const PlyProperty& pr = e.props[k];
                const Role r = plan.roles[k];
                if (!pr.is_list) {
                    if (r == Role::X || r == Role::Y || r == Role::Z) xyz[int(r) - int(Role::X)] = number(e, i, pr);
                    else token(e, i);
                    continue;
                }
                const int64_t n = integer(e, i, pr.count_type, pr.name);
                if (n < 0) fail(e, i, "negative list length " + std::to_string(n));
                // a list item is at least 2 bytes of text
                if (uint64_t(n) > (body_.size() - tt_.offset() + 1) / 2)
                    fail(e, i, "list of " + std::to_string(n) + " items runs past the end of the file");
                if (r == Role::FaceIndices) {
                    poly_.resize(size_t(n));
                    for (int64_t k2 = 0; k2 < n; ++k2) {
                        const int64_t v = integer(e, i, pr.type, pr.name);
                        if (v < 0 || uint64_t(v) >= nverts_)
                            fail(e, i, "vertex index " + std::to_string(v) + " out of range (" + std::to_string(nverts_) + " vertices)");
                        poly_[size_t(k2)] = uint32_t(v);
                    }
                    mb_.add_polygon(poly_.data(), size_t(n));
                } else {
                    for (int64_t k2 = 0; k2 < n; ++k2) token(e, i);
                }
            }
            if (plan.is_vertex) mb_.add_vertex(xyz[0], xyz[1], xyz[2], [&] { return line_where(tt_.line()); });
        }
    }

    void finish() {
        std::string_view tok;
        if (tt_.next(tok))
            throw DataError(file_, line_where(tt_.line()),
                            "unexpected " + quote_token(tok) + " after the last element (do the header counts match?)");
    }

private:
    [[noreturn]] void fail(const PlyElement& e, uint64_t i, const std::string& msg) const {
        throw DataError(file_, line_where(tt_.line()), instance_name(e, i) + ": " + msg);
    }
    std::string_view token(const PlyElement& e, uint64_t i) {
        std::string_view tok;
        if (!tt_.next(tok)) fail(e, i, "unexpected end of file (truncated?)");
        return tok;
    }
    double number(const PlyElement& e, uint64_t i, const PlyProperty& pr) {
        const auto tok = token(e, i);
        if (ply_type_is_integer(pr.type)) return double(integer_of(tok, e, i, pr.type, pr.name));
        const auto v = parse_float(tok);
        if (!v) fail(e, i, "property " + pr.name + ": expected a number, got " + quote_token(tok));
        return *v;
    }
    int64_t integer(const PlyElement& e, uint64_t i, PlyType t, const std::string& name) {
        return integer_of(token(e, i), e, i, t, name);
    }
    int64_t integer_of(std::string_view tok, const PlyElement& e, uint64_t i, PlyType t, const std::string& name) {
        const auto v = parse_int(tok);
        if (!v) fail(e, i, "property " + name + ": expected an integer, got " + quote_token(tok));
        const int bits = int(ply_type_size(t)) * 8;
        const bool is_signed = t == PlyType::I8 || t == PlyType::I16 || t == PlyType::I32;
        const int64_t lo = is_signed ? -(int64_t(1) << (bits - 1)) : 0;
        const int64_t hi = is_signed ? (int64_t(1) << (bits - 1)) - 1 : (int64_t(1) << bits) - 1;
        if (*v < lo || *v > hi)
            fail(e, i, "property " + name + ": " + std::to_string(*v) + " does not fit type " + ply_type_name(t));
        return *v;
    }

    std::string_view body_;
    TextTokens tt_;
    const std::string& file_;
    MeshBuilder& mb_;
    uint64_t nverts_;
    std::vector<uint32_t> poly_;
};

}  // namespace

Mesh parse_ply(std::string_view bytes, const std::string& file, MeshLoadInfo* info) {
    const PlyHeader h = parse_ply_header(bytes, file);
    uint64_t nverts = 0;
    const std::vector<Plan> plans = make_plans(h, file, nverts);
    MeshBuilder mb(file);
    if (h.encoding == PlyEncoding::Ascii) {
        AsciiBody body(bytes, h, file, mb, nverts);
        for (const auto& p : plans) body.read(p);
        body.finish();
    } else {
        BinaryBody body(bytes, h, file, mb, nverts);
        for (const auto& p : plans) body.read(p);
        body.finish();
    }
    return mb.finish(info);
}

}  // namespace cadmate::detail
