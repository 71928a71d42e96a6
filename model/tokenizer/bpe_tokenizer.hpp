// A Hugging Face tokenizer.json of the byte-level BPE family (GPT-2, Qwen2/Qwen3): added
// tokens are split out first, the rest is NFC-normalised, split by the pre-tokenizer regex,
// mapped to the byte alphabet and merged by BPE rank. Decoding inverts the byte mapping.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <unordered_map>
#include <vector>

#include "model/tokenizer/regex_split.hpp"

namespace cadmate::model {

struct AddedToken {
    int id = 0;
    std::string content;
    bool special = false;
};

class BpeTokenizer {
public:
    // `label` names the source in errors.
    static BpeTokenizer from_json_text(std::string_view json, const std::string& label);
    static BpeTokenizer from_file(const std::string& path);

    std::vector<int> encode(std::string_view text) const;  // added tokens recognised in text
    // Raw bytes (may end in a partial UTF-8 sequence); special added tokens dropped if asked;
    // ids with no token are skipped.
    std::string decode(const std::vector<int>& ids, bool skip_special = false) const;

    std::optional<int> token_id(const std::string& token) const;  // vocab or added token
    std::optional<std::string> id_token(int id) const;
    const std::vector<AddedToken>& added_tokens() const { return added_; }
    int max_id() const { return static_cast<int>(id_to_token_.size()) - 1; }

private:
    BpeTokenizer() = default;
    void encode_ordinary(std::string_view text, std::vector<int>& out) const;
    void bpe(const std::string& piece, std::vector<int>& out) const;

    bool nfc_ = false;
    std::shared_ptr<RegexSplitter> splitter_;  // null: the whole segment is one piece
    bool ignore_merges_ = false;
    std::unordered_map<std::string, int> vocab_;
    std::unordered_map<std::string, int> merge_rank_;  // "a b" -> rank (symbols never hold ' ')
    std::vector<std::string> id_to_token_;
    std::vector<AddedToken> added_;  // longest first, for leftmost-longest matching
    std::unordered_map<int, std::size_t> added_by_id_;
};

}  // namespace cadmate::model
