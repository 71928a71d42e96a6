// assembly.json <-> Assembly. Parsing checks the shape of every field (types, lengths,
// finite numbers) and names the field path in errors; the rules between fields (ids,
// base, trajectories, order) are validate_assembly's job (assembly_validate.cpp).
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "data/assembly.hpp"

namespace cadmate::detail {

inline constexpr const char* kAssemblyFormat = "cadmate-assembly/1";

// Parses assembly.json text. `file` names it in errors (DataError(file, field path, ...)).
// *id_out receives the assembly id as soon as it is known (for error bookkeeping).
Assembly assembly_from_json_text(const std::string& text, const std::string& file, std::string* id_out);

// Field names in SPEC 2's order; absent optional fields stay absent so a write -> load
// round trip gives back the same Assembly.
nlohmann::ordered_json assembly_to_json(const Assembly& a);

// "line L, column C" for a byte offset into text (nlohmann reports offsets).
std::string text_position(const std::string& text, size_t byte);

}  // namespace cadmate::detail
