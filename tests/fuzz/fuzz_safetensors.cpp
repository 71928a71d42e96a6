// libFuzzer target for the safetensors header parser: any byte string is a file image. A
// ModelError is the expected answer to bad input; a crash, a sanitizer report, another
// exception, or a tensor view outside the image or of the wrong size is a bug.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>
#include <vector>

#include "model/checkpoint/safetensors.hpp"
#include "model/common/model_error.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    const std::string_view bytes(reinterpret_cast<const char*>(data), size);
    try {
        const auto idx = cadmate::model::parse_safetensors(bytes, "fuzz");
        for (const auto& [name, t] : idx.tensors) {
            if (t.data.data() < bytes.data() || t.data.data() + t.data.size() > bytes.data() + bytes.size()) std::abort();
            if (t.numel * cadmate::model::dtype_size(t.dtype) != t.data.size()) std::abort();
            std::size_t n = 1;
            for (const auto d : t.shape) n *= static_cast<std::size_t>(d);
            if (n != t.numel) std::abort();
            // Reading every element is what a load does; ASan checks it stays in bounds.
            if (cadmate::model::dtype_is_loadable(t.dtype) && t.numel <= (1u << 20)) {
                std::vector<float> out(t.numel);
                cadmate::model::convert_to_f32(t.dtype, t.data.data(), t.numel, out.data());
            }
        }
    } catch (const cadmate::model::ModelError&) {
    }
    return 0;
}
