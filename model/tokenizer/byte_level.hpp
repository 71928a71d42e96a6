// GPT-2's byte-level alphabet: every byte maps to one printable code point (space -> 'Ġ'),
// so BPE runs over text that has no control characters or bare spaces.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>

namespace cadmate::model {

// UTF-8 of the code point standing for byte b.
const std::string& byte_to_unicode(std::uint8_t b);
// The byte a code point stands for, or -1 when it is not in the alphabet.
int unicode_to_byte(std::uint32_t cp);
// Maps raw bytes to the alphabet's UTF-8.
std::string bytes_to_alphabet(std::string_view bytes);
// Appends the UTF-8 of a code point.
void append_utf8(std::string& out, std::uint32_t cp);
// Decodes one UTF-8 code point at s[i] (i advances); returns false on malformed input
// (overlong forms, surrogates and code points past U+10FFFF included).
bool next_utf8(std::string_view s, std::size_t& i, std::uint32_t& cp);

}  // namespace cadmate::model
