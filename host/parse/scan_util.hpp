// Byte-level helpers of the action-language parser: ASCII classes, UTF-8 validation and
// printable excerpts of arbitrary input bytes for error messages.
#pragma once

#include <fmt/format.h>

#include <cstddef>
#include <string>
#include <string_view>

namespace cadmate::parse_detail {

inline constexpr size_t npos = std::string_view::npos;

// ASCII whitespace: space, \t, \n, \v, \f, \r. Nothing else (no NBSP, no Unicode spaces).
inline bool is_ws(unsigned char c) { return c == ' ' || (c >= '\t' && c <= '\r'); }
inline bool is_digit(unsigned char c) { return c >= '0' && c <= '9'; }
inline bool is_ident(unsigned char c) {
    return is_digit(c) || (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || c == '_';
}

inline size_t skip_ws(std::string_view s, size_t i) {
    while (i < s.size() && is_ws(static_cast<unsigned char>(s[i]))) ++i;
    return i;
}

// Length of the well-formed UTF-8 sequence starting at s[i] (1-4), or 0 if the bytes
// there are not one (overlong forms, surrogates and code points > U+10FFFF are invalid).
size_t utf8_seq_len(std::string_view s, size_t i);
// Offset of the first byte that does not start a well-formed sequence, npos if none.
size_t first_invalid_utf8(std::string_view s);

// An excerpt of the input for a message: at most max_bytes of s from offset i, quoted and
// escaped so the result is printable ASCII or valid UTF-8 whatever the input holds.
// token: stop at the first delimiter (whitespace , [ ] <) so a bad number shows alone.
// end: show nothing from there on (the end of a run of stray text).
struct Quoted {
    std::string_view s;
    size_t i = 0;
    size_t max_bytes = 40;
    bool token = false;
    size_t end = std::string_view::npos;
};
std::string render(const Quoted& q);

}  // namespace cadmate::parse_detail

template <>
struct fmt::formatter<cadmate::parse_detail::Quoted> : fmt::formatter<std::string_view> {
    template <class Ctx>
    auto format(const cadmate::parse_detail::Quoted& q, Ctx& ctx) const {
        const std::string r = cadmate::parse_detail::render(q);
        return fmt::formatter<std::string_view>::format(std::string_view(r), ctx);
    }
};
