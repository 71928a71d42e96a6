// Whole-file text reads for the small JSON files of a checkpoint directory.
#pragma once

#include <string>

namespace cadmate::model {

std::string read_text_file(const std::string& path);  // throws ModelError naming the path
bool file_exists(const std::string& path);

}  // namespace cadmate::model
