#include "model/checkpoint/read_text.hpp"

#include <filesystem>
#include <fstream>
#include <sstream>

#include "model/common/model_error.hpp"

namespace cadmate::model {

std::string read_text_file(const std::string& path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw ModelError(path + ": cannot open");
    std::ostringstream ss;
    ss << in.rdbuf();
    return ss.str();
}

bool file_exists(const std::string& path) {
    std::error_code ec;
    return std::filesystem::is_regular_file(path, ec);
}

}  // namespace cadmate::model
