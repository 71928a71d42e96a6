#include "model/checkpoint/safetensors.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <limits>
#include <tuple>

#include "model/common/model_error.hpp"

namespace cadmate::model {

namespace {

[[noreturn]] void fail(const std::string& label, const std::string& what) {
    throw ModelError(label + ": " + what);
}

std::uint64_t get_u64(const nlohmann::json& v, const std::string& label, const std::string& what) {
    if (!v.is_number_unsigned()) {
        if (v.is_number_integer() && v.get<std::int64_t>() >= 0) return v.get<std::uint64_t>();
        fail(label, what + " must be a non-negative integer");
    }
    return v.get<std::uint64_t>();
}

TensorView parse_entry(const std::string& name, const nlohmann::json& e, std::uint64_t data_size,
                       std::string_view data, const std::string& label) {
    const std::string where = "tensor '" + name + "'";
    if (!e.is_object()) fail(label, where + ": entry is not an object");
    for (const char* key : {"dtype", "shape", "data_offsets"})
        if (!e.contains(key)) fail(label, where + ": missing '" + key + "'");
    if (e.size() != 3) fail(label, where + ": unexpected fields (want dtype, shape, data_offsets)");
    TensorView t;
    t.name = name;
    if (!e["dtype"].is_string()) fail(label, where + ": dtype is not a string");
    const auto dt = parse_dtype(e["dtype"].get<std::string>());
    if (!dt) fail(label, where + ": unknown dtype '" + e["dtype"].get<std::string>() + "'");
    t.dtype = *dt;
    const auto& shape = e["shape"];
    if (!shape.is_array()) fail(label, where + ": shape is not an array");
    if (shape.size() > 16) fail(label, where + ": shape has more than 16 dimensions");
    std::uint64_t numel = 1;
    for (const auto& d : shape) {
        const std::uint64_t n = get_u64(d, label, where + ": shape entry");
        if (n > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max()))
            fail(label, where + ": shape entry too large");
        if (n != 0 && numel > std::numeric_limits<std::uint64_t>::max() / n)
            fail(label, where + ": element count overflows");
        numel *= n;
        t.shape.push_back(static_cast<std::int64_t>(n));
    }
    const std::uint64_t esize = dtype_size(t.dtype);
    if (numel > std::numeric_limits<std::uint64_t>::max() / esize) fail(label, where + ": byte size overflows");
    const std::uint64_t nbytes = numel * esize;
    const auto& off = e["data_offsets"];
    if (!off.is_array() || off.size() != 2) fail(label, where + ": data_offsets must be [begin, end]");
    const std::uint64_t begin = get_u64(off[0], label, where + ": data_offsets begin");
    const std::uint64_t end = get_u64(off[1], label, where + ": data_offsets end");
    if (begin > end) fail(label, where + ": data_offsets begin > end");
    if (end > data_size)
        fail(label, where + ": data_offsets end " + std::to_string(end) + " past the data section (" +
                        std::to_string(data_size) + " bytes)");
    if (end - begin != nbytes)
        fail(label, where + ": data_offsets span " + std::to_string(end - begin) + " bytes but shape x " +
                        std::string(dtype_name(t.dtype)) + " needs " + std::to_string(nbytes));
    if (numel > std::numeric_limits<std::size_t>::max()) fail(label, where + ": too large");
    t.numel = static_cast<std::size_t>(numel);
    t.data = data.substr(static_cast<std::size_t>(begin), static_cast<std::size_t>(nbytes));
    return t;
}

}  // namespace

SafetensorsIndex parse_safetensors(std::string_view bytes, const std::string& label) {
    if (bytes.size() < 8) fail(label, "file shorter than the 8-byte header length");
    std::uint64_t n = 0;
    for (int i = 7; i >= 0; --i) n = (n << 8) | static_cast<unsigned char>(bytes[static_cast<std::size_t>(i)]);
    if (n > kMaxSafetensorsHeader) fail(label, "header length " + std::to_string(n) + " exceeds the 100 MiB limit");
    if (n > bytes.size() - 8)
        fail(label, "header length " + std::to_string(n) + " past the end of the file (" +
                        std::to_string(bytes.size()) + " bytes)");
    const std::string_view header = bytes.substr(8, static_cast<std::size_t>(n));
    const std::string_view data = bytes.substr(8 + static_cast<std::size_t>(n));
    nlohmann::json j = nlohmann::json::parse(header.begin(), header.end(), nullptr, /*allow_exceptions=*/false);
    if (j.is_discarded()) fail(label, "header is not valid JSON");
    if (!j.is_object()) fail(label, "header is not a JSON object");

    SafetensorsIndex idx;
    std::vector<std::tuple<std::uint64_t, std::uint64_t, std::string>> spans;  // to check overlap
    for (auto it = j.begin(); it != j.end(); ++it) {
        if (it.key() == "__metadata__") {
            if (!it.value().is_object()) fail(label, "__metadata__ is not an object");
            for (auto m = it.value().begin(); m != it.value().end(); ++m) {
                if (!m.value().is_string()) fail(label, "__metadata__ '" + m.key() + "' is not a string");
                idx.metadata[m.key()] = m.value().get<std::string>();
            }
            continue;
        }
        TensorView t = parse_entry(it.key(), it.value(), data.size(), data, label);
        const auto begin = static_cast<std::uint64_t>(t.data.data() - data.data());
        if (t.data.size() > 0) spans.emplace_back(begin, begin + t.data.size(), it.key());
        idx.tensors.emplace(it.key(), std::move(t));
    }
    std::sort(spans.begin(), spans.end());
    for (std::size_t i = 1; i < spans.size(); ++i)
        if (std::get<0>(spans[i]) < std::get<1>(spans[i - 1]))
            fail(label, "tensors '" + std::get<2>(spans[i - 1]) + "' and '" + std::get<2>(spans[i]) +
                            "' overlap in the data section");
    return idx;
}

SafetensorsFile::SafetensorsFile(const std::string& path)
    : map_(std::make_unique<MappedFile>(path)), index_(parse_safetensors(map_->bytes(), path)) {}

}  // namespace cadmate::model
