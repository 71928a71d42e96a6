// PLY header: format line, elements with their counts and properties (scalar or list).
// Internal to the PLY reader.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

namespace cadmate::detail {

enum class PlyType : uint8_t { I8, U8, I16, U16, I32, U32, F32, F64 };
enum class PlyEncoding { Ascii, BinaryLittleEndian, BinaryBigEndian };

size_t ply_type_size(PlyType t);
bool ply_type_is_integer(PlyType t);
const char* ply_type_name(PlyType t);

struct PlyProperty {
    std::string name;
    bool is_list = false;
    PlyType count_type = PlyType::U8;  // lists only
    PlyType type = PlyType::F32;       // scalar type, or the list's item type
};

struct PlyElement {
    std::string name;
    uint64_t count = 0;
    std::vector<PlyProperty> props;
    size_t line = 0;  // header line of "element ..."
};

struct PlyHeader {
    PlyEncoding encoding = PlyEncoding::Ascii;
    std::vector<PlyElement> elements;
    size_t body_offset = 0;  // first byte after "end_header\n"
    size_t body_line = 0;    // line number of the first body line (ascii)
};

// Throws DataError(file, "line N", ...) on anything malformed.
PlyHeader parse_ply_header(std::string_view bytes, const std::string& file);

}  // namespace cadmate::detail
