// A read-only memory map of a whole file (checkpoints are far larger than we want to copy).
#pragma once

#include <cstddef>
#include <string>
#include <string_view>

namespace cadmate::model {

class MappedFile {
public:
    explicit MappedFile(const std::string& path);  // throws ModelError naming the path
    ~MappedFile();
    MappedFile(const MappedFile&) = delete;
    MappedFile& operator=(const MappedFile&) = delete;

    std::string_view bytes() const { return {static_cast<const char*>(data_), size_}; }
    const std::string& path() const { return path_; }

private:
    std::string path_;
    void* data_ = nullptr;
    std::size_t size_ = 0;
};

}  // namespace cadmate::model
