// Input errors: always name the file and the field or line, so a user can fix the input.
#pragma once

#include <stdexcept>
#include <string>

namespace cadmate {

class DataError : public std::runtime_error {
public:
    // what() = "<file>: <where>: <message>" (where = field path such as parts[2].final_pose[3],
    // or "line 17"); `where` may be empty.
    DataError(const std::string& file, const std::string& where, const std::string& message)
        : std::runtime_error(file + (where.empty() ? "" : ": " + where) + ": " + message),
          file_(file), where_(where) {}
    const std::string& file() const { return file_; }
    const std::string& where() const { return where_; }

private:
    std::string file_, where_;
};

}  // namespace cadmate
