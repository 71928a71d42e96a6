#include "model/tokenizer/normalize.hpp"

#include <utf8proc.h>

#include <cstdlib>

#include "model/common/model_error.hpp"
#include "model/tokenizer/byte_level.hpp"

namespace cadmate::model {

std::string nfc(std::string_view text) {
    if (text.empty()) return {};
    utf8proc_uint8_t* out = nullptr;
    const auto n = utf8proc_map(reinterpret_cast<const utf8proc_uint8_t*>(text.data()),
                                static_cast<utf8proc_ssize_t>(text.size()), &out,
                                static_cast<utf8proc_option_t>(UTF8PROC_STABLE | UTF8PROC_COMPOSE));
    if (n < 0) {
        std::size_t i = 0;
        std::uint32_t cp;
        while (i < text.size() && next_utf8(text, i, cp)) {}
        throw ModelError("text is not valid UTF-8 (byte " + std::to_string(i) + "): " + utf8proc_errmsg(n));
    }
    std::string s(reinterpret_cast<const char*>(out), static_cast<std::size_t>(n));
    std::free(out);
    return s;
}

std::string utf8_lossy(std::string_view bytes) {
    std::string out;
    out.reserve(bytes.size());
    std::size_t i = 0;
    while (i < bytes.size()) {
        const std::size_t start = i;
        std::uint32_t cp;
        if (next_utf8(bytes, i, cp)) {
            out.append(bytes.substr(start, i - start));
        } else {
            out += "\xEF\xBF\xBD";
            i = start + 1;
        }
    }
    return out;
}

}  // namespace cadmate::model
