// Unicode normalisation of tokenizer input (utf8proc) and UTF-8 checks.
#pragma once

#include <string>
#include <string_view>

namespace cadmate::model {

// NFC of valid UTF-8; throws ModelError naming the first bad byte otherwise.
std::string nfc(std::string_view text);
// Replaces malformed UTF-8 sequences with U+FFFD (what HF's decode does for partial bytes).
std::string utf8_lossy(std::string_view bytes);

}  // namespace cadmate::model
