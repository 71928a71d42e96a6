// Whole-file reads and writes with DataError on failure (naming the file and the OS reason).
#pragma once

#include <string>
#include <string_view>

namespace cadmate::detail {

std::string read_file(const std::string& path);
// Writes through a temporary beside the target and renames, so a failed write never
// leaves a half-written file where a good one was.
void write_file(const std::string& path, std::string_view bytes);

}  // namespace cadmate::detail
