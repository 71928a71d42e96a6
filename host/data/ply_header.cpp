#include "data/ply_header.hpp"

#include "data/errors.hpp"
#include "data/mesh_parse_util.hpp"

namespace cadmate::detail {
namespace {

struct TypeName {
    const char* name;
    PlyType type;
};
// Both the original names and the sized aliases (PLY 1.0 as written by numpy-era tools).
constexpr TypeName kTypeNames[] = {
    {"char", PlyType::I8},    {"int8", PlyType::I8},      {"uchar", PlyType::U8},    {"uint8", PlyType::U8},
    {"short", PlyType::I16},  {"int16", PlyType::I16},    {"ushort", PlyType::U16},  {"uint16", PlyType::U16},
    {"int", PlyType::I32},    {"int32", PlyType::I32},    {"uint", PlyType::U32},    {"uint32", PlyType::U32},
    {"float", PlyType::F32},  {"float32", PlyType::F32},  {"double", PlyType::F64},  {"float64", PlyType::F64},
};

bool type_from_name(std::string_view s, PlyType& out) {
    for (const auto& t : kTypeNames)
        if (s == t.name) {
            out = t.type;
            return true;
        }
    return false;
}

std::vector<std::string_view> split_words(std::string_view line) {
    std::vector<std::string_view> words;
    size_t i = 0;
    while (i < line.size()) {
        while (i < line.size() && (line[i] == ' ' || line[i] == '\t')) ++i;
        const size_t start = i;
        while (i < line.size() && line[i] != ' ' && line[i] != '\t') ++i;
        if (i > start) words.push_back(line.substr(start, i - start));
    }
    return words;
}

}  // namespace

size_t ply_type_size(PlyType t) {
    switch (t) {
        case PlyType::I8: case PlyType::U8: return 1;
        case PlyType::I16: case PlyType::U16: return 2;
        case PlyType::I32: case PlyType::U32: case PlyType::F32: return 4;
        case PlyType::F64: return 8;
    }
    return 1;
}

bool ply_type_is_integer(PlyType t) { return t != PlyType::F32 && t != PlyType::F64; }

const char* ply_type_name(PlyType t) {
    switch (t) {
        case PlyType::I8: return "char";
        case PlyType::U8: return "uchar";
        case PlyType::I16: return "short";
        case PlyType::U16: return "ushort";
        case PlyType::I32: return "int";
        case PlyType::U32: return "uint";
        case PlyType::F32: return "float";
        case PlyType::F64: return "double";
    }
    return "?";
}

PlyHeader parse_ply_header(std::string_view bytes, const std::string& file) {
    PlyHeader h;
    size_t pos = 0, line_no = 0;
    bool have_format = false;
    for (;;) {
        if (pos >= bytes.size())
            throw DataError(file, line_where(line_no), "unexpected end of file inside the header (no 'end_header')");
        const size_t nl = bytes.find('\n', pos);
        if (nl == std::string_view::npos)
            throw DataError(file, line_where(line_no + 1), "unexpected end of file inside the header (no 'end_header')");
        std::string_view line = bytes.substr(pos, nl - pos);
        if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
        pos = nl + 1;
        ++line_no;
        const std::string where = line_where(line_no);

        if (line_no == 1) {
            if (line != "ply") throw DataError(file, where, "not a PLY file (first line must be 'ply')");
            continue;
        }
        const auto w = split_words(line);
        if (w.empty()) continue;
        const std::string_view key = w[0];
        if (key == "comment" || key == "obj_info") continue;
        if (key == "end_header") {
            if (!have_format) throw DataError(file, where, "header has no 'format' line");
            h.body_offset = pos;
            h.body_line = line_no + 1;
            return h;
        }
        if (key == "format") {
            if (have_format) throw DataError(file, where, "second 'format' line");
            if (w.size() != 3) throw DataError(file, where, "expected 'format <ascii|binary_little_endian|binary_big_endian> 1.0'");
            if (w[1] == "ascii") h.encoding = PlyEncoding::Ascii;
            else if (w[1] == "binary_little_endian") h.encoding = PlyEncoding::BinaryLittleEndian;
            else if (w[1] == "binary_big_endian") h.encoding = PlyEncoding::BinaryBigEndian;
            else throw DataError(file, where, "unknown PLY format " + quote_token(w[1]));
            if (w[2] != "1.0") throw DataError(file, where, "unsupported PLY version " + quote_token(w[2]) + " (expected 1.0)");
            have_format = true;
            continue;
        }
        if (key == "element") {
            if (w.size() != 3) throw DataError(file, where, "expected 'element <name> <count>'");
            const auto n = parse_int(w[2]);
            if (!n || *n < 0) throw DataError(file, where, "element count must be a non-negative integer, got " + quote_token(w[2]));
            for (const auto& e : h.elements)
                if (e.name == w[1]) throw DataError(file, where, "element " + quote_token(w[1]) + " declared twice");
            PlyElement e;
            e.name = std::string(w[1]);
            e.count = uint64_t(*n);
            e.line = line_no;
            h.elements.push_back(std::move(e));
            continue;
        }
        if (key == "property") {
            if (h.elements.empty()) throw DataError(file, where, "'property' before any 'element'");
            PlyProperty p;
            if (w.size() >= 2 && w[1] == "list") {
                if (w.size() != 5) throw DataError(file, where, "expected 'property list <count type> <item type> <name>'");
                if (!type_from_name(w[2], p.count_type)) throw DataError(file, where, "unknown type " + quote_token(w[2]));
                if (!type_from_name(w[3], p.type)) throw DataError(file, where, "unknown type " + quote_token(w[3]));
                if (!ply_type_is_integer(p.count_type))
                    throw DataError(file, where, "list count type must be an integer type, got " + quote_token(w[2]));
                p.is_list = true;
                p.name = std::string(w[4]);
            } else {
                if (w.size() != 3) throw DataError(file, where, "expected 'property <type> <name>'");
                if (!type_from_name(w[1], p.type)) throw DataError(file, where, "unknown type " + quote_token(w[1]));
                p.name = std::string(w[2]);
            }
            for (const auto& q : h.elements.back().props)
                if (q.name == p.name) throw DataError(file, where, "property " + quote_token(p.name) + " declared twice");
            h.elements.back().props.push_back(std::move(p));
            continue;
        }
        throw DataError(file, where, "unknown header keyword " + quote_token(key));
    }
}

}  // namespace cadmate::detail
