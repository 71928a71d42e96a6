// The safetensors format: an 8-byte little-endian header length N, N bytes of JSON
// ({name: {dtype, shape, data_offsets: [begin, end]}, "__metadata__": {str: str}}), then the
// data. Every field is checked against the bytes actually present, so a corrupt or hostile
// file is a ModelError naming the file and tensor, never an out-of-bounds read.
#pragma once

#include <cstddef>
#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "model/checkpoint/dtype.hpp"
#include "model/checkpoint/mapped_file.hpp"

namespace cadmate::model {

struct TensorView {
    std::string name;
    DType dtype = DType::F32;
    std::vector<std::int64_t> shape;
    std::size_t numel = 0;
    std::string_view data;  // exactly numel * dtype_size bytes, inside the file's data section
};

// Headers longer than this are refused before any parsing (the reference implementation's
// own limit), so a forged length cannot make us allocate or scan gigabytes.
constexpr std::uint64_t kMaxSafetensorsHeader = 100ull << 20;

struct SafetensorsIndex {
    std::map<std::string, TensorView> tensors;
    std::map<std::string, std::string> metadata;
};

// Parses and validates a whole file image; views point into `bytes`. `label` names the
// file in error messages.
SafetensorsIndex parse_safetensors(std::string_view bytes, const std::string& label);

// A mapped file together with its validated index (views stay valid while it lives).
class SafetensorsFile {
public:
    explicit SafetensorsFile(const std::string& path);
    const SafetensorsIndex& index() const { return index_; }
    const std::string& path() const { return map_->path(); }

private:
    std::unique_ptr<MappedFile> map_;
    SafetensorsIndex index_;
};

}  // namespace cadmate::model
