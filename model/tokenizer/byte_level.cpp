#include "model/tokenizer/byte_level.hpp"

#include <unordered_map>
#include <vector>

namespace cadmate::model {

namespace {

struct Alphabet {
    std::array<std::string, 256> to_unicode;
    std::unordered_map<std::uint32_t, int> to_byte;
    Alphabet() {
        // bytes_to_unicode() of GPT-2: printable Latin-1 ranges keep their code point, the
        // other 68 bytes take 256, 257, ... in byte order.
        std::array<std::uint32_t, 256> cp{};
        std::array<bool, 256> kept{};
        for (int b = '!'; b <= '~'; ++b) kept[b] = true;
        for (int b = 0xA1; b <= 0xAC; ++b) kept[b] = true;
        for (int b = 0xAE; b <= 0xFF; ++b) kept[b] = true;
        std::uint32_t next = 256;
        for (int b = 0; b < 256; ++b) cp[b] = kept[b] ? static_cast<std::uint32_t>(b) : next++;
        for (int b = 0; b < 256; ++b) {
            append_utf8(to_unicode[b], cp[b]);
            to_byte[cp[b]] = b;
        }
    }
};

const Alphabet& alphabet() {
    static const Alphabet a;
    return a;
}

}  // namespace

void append_utf8(std::string& out, std::uint32_t cp) {
    if (cp < 0x80) {
        out += static_cast<char>(cp);
    } else if (cp < 0x800) {
        out += static_cast<char>(0xC0 | (cp >> 6));
        out += static_cast<char>(0x80 | (cp & 0x3F));
    } else if (cp < 0x10000) {
        out += static_cast<char>(0xE0 | (cp >> 12));
        out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
        out += static_cast<char>(0x80 | (cp & 0x3F));
    } else {
        out += static_cast<char>(0xF0 | (cp >> 18));
        out += static_cast<char>(0x80 | ((cp >> 12) & 0x3F));
        out += static_cast<char>(0x80 | ((cp >> 6) & 0x3F));
        out += static_cast<char>(0x80 | (cp & 0x3F));
    }
}

bool next_utf8(std::string_view s, std::size_t& i, std::uint32_t& cp) {
    const auto c = static_cast<unsigned char>(s[i]);
    int len = c < 0x80 ? 1 : (c >> 5) == 6 ? 2 : (c >> 4) == 14 ? 3 : (c >> 3) == 30 ? 4 : 0;
    if (len == 0 || i + static_cast<std::size_t>(len) > s.size()) return false;
    cp = len == 1 ? c : len == 2 ? (c & 0x1F) : len == 3 ? (c & 0x0F) : (c & 0x07);
    for (int k = 1; k < len; ++k) {
        const auto d = static_cast<unsigned char>(s[i + static_cast<std::size_t>(k)]);
        if ((d >> 6) != 2) return false;
        cp = (cp << 6) | (d & 0x3F);
    }
    // Strict UTF-8: no overlong forms, surrogates or code points past U+10FFFF.
    static constexpr std::uint32_t kMin[] = {0, 0, 0x80, 0x800, 0x10000};
    if (cp < kMin[len] || (cp >= 0xD800 && cp <= 0xDFFF) || cp > 0x10FFFF) return false;
    i += static_cast<std::size_t>(len);
    return true;
}

const std::string& byte_to_unicode(std::uint8_t b) { return alphabet().to_unicode[b]; }

int unicode_to_byte(std::uint32_t cp) {
    const auto& m = alphabet().to_byte;
    const auto it = m.find(cp);
    return it == m.end() ? -1 : it->second;
}

std::string bytes_to_alphabet(std::string_view bytes) {
    std::string out;
    out.reserve(bytes.size() * 2);
    for (const char c : bytes) out += byte_to_unicode(static_cast<std::uint8_t>(c));
    return out;
}

}  // namespace cadmate::model
