#include "parse/scan_util.hpp"

#include <cstdint>
#include <cstring>

namespace cadmate::parse_detail {

size_t utf8_seq_len(std::string_view s, size_t i) {
    const size_t n = s.size();
    const auto b = [&](size_t k) { return static_cast<unsigned char>(s[k]); };
    const unsigned char c = b(i);
    if (c < 0x80) return 1;
    const auto cont = [&](size_t k) { return k < n && (b(k) & 0xC0) == 0x80; };
    if (c >= 0xC2 && c <= 0xDF) return cont(i + 1) ? 2 : 0;
    if (c >= 0xE0 && c <= 0xEF) {
        if (!cont(i + 1) || !cont(i + 2)) return 0;
        const unsigned char c1 = b(i + 1);
        if (c == 0xE0 && c1 < 0xA0) return 0;   // overlong
        if (c == 0xED && c1 >= 0xA0) return 0;  // UTF-16 surrogates
        return 3;
    }
    if (c >= 0xF0 && c <= 0xF4) {
        if (!cont(i + 1) || !cont(i + 2) || !cont(i + 3)) return 0;
        const unsigned char c1 = b(i + 1);
        if (c == 0xF0 && c1 < 0x90) return 0;   // overlong
        if (c == 0xF4 && c1 >= 0x90) return 0;  // > U+10FFFF
        return 4;
    }
    return 0;  // continuation byte, C0/C1 or F5..FF
}

size_t first_invalid_utf8(std::string_view s) {
    const size_t n = s.size();
    size_t i = 0;
    while (i < n) {
        // ASCII fast path, eight bytes at a time: model output is mostly ASCII.
        if (i + 8 <= n) {
            uint64_t w;
            std::memcpy(&w, s.data() + i, 8);
            if ((w & 0x8080808080808080ull) == 0) {
                i += 8;
                continue;
            }
        }
        const size_t len = utf8_seq_len(s, i);
        if (len == 0) return i;
        i += len;
    }
    return npos;
}

namespace {

bool is_delimiter(unsigned char c) { return is_ws(c) || c == ',' || c == '[' || c == ']' || c == '<'; }

void append_hex(std::string& out, unsigned char c) {
    static const char* hex = "0123456789ABCDEF";
    out += "\\x";
    out += hex[c >> 4];
    out += hex[c & 15];
}

}  // namespace

std::string render(const Quoted& q) {
    const std::string_view s = q.s.substr(0, q.end);
    if (q.i >= s.size()) return "end of text";
    std::string out = "'";
    size_t j = q.i;
    const size_t limit = q.i + q.max_bytes;
    bool cut = false;  // stopped inside the text to show: add "..."
    while (j < s.size()) {
        const unsigned char c = static_cast<unsigned char>(s[j]);
        if (q.token && is_delimiter(c)) {
            if (j == q.i) {  // a lone delimiter is the whole token
                if (is_ws(c)) append_hex(out, c);
                else out += static_cast<char>(c);
                ++j;
            }
            break;
        }
        if (j >= limit) {
            cut = true;
            break;
        }
        if (c >= 0x20 && c < 0x7F) {
            if (c == '\'' || c == '\\') out += '\\';
            out += static_cast<char>(c);
            ++j;
        } else if (c == '\n') {
            out += "\\n", ++j;
        } else if (c == '\t') {
            out += "\\t", ++j;
        } else if (c == '\r') {
            out += "\\r", ++j;
        } else if (c < 0x80) {
            append_hex(out, c), ++j;
        } else {
            const size_t len = utf8_seq_len(s, j);
            if (len == 0) {
                append_hex(out, c), ++j;
            } else if (j + len > limit) {
                cut = true;  // a character cut by the window is left out, not half-printed
                break;
            } else {
                out.append(s.data() + j, len);
                j += len;
            }
        }
    }
    out += '\'';
    if (cut) out += "...";
    return out;
}

}  // namespace cadmate::parse_detail
