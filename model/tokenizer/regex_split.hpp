// A tokenizers "Split" pre-tokenizer with behaviour Isolated: the regex's matches and the
// gaps between them become separate pieces. PCRE2 in UTF + UCP mode, so \p{L}, \s and the
// case-insensitive contractions mean what they mean in the Rust regex crate.
#pragma once

#include <memory>
#include <string>
#include <string_view>
#include <vector>

namespace cadmate::model {

class RegexSplitter {
public:
    explicit RegexSplitter(const std::string& pattern);  // throws ModelError on a bad pattern
    ~RegexSplitter();
    RegexSplitter(const RegexSplitter&) = delete;
    RegexSplitter& operator=(const RegexSplitter&) = delete;

    // Pieces of valid UTF-8 `text`, in order; their concatenation is `text`.
    std::vector<std::string_view> split(std::string_view text) const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace cadmate::model
