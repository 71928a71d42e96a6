#include "model/tokenizer/bpe_tokenizer.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <climits>

#include "model/checkpoint/read_text.hpp"
#include "model/common/model_error.hpp"
#include "model/tokenizer/byte_level.hpp"
#include "model/tokenizer/normalize.hpp"

namespace cadmate::model {

namespace {

using nlohmann::json;

[[noreturn]] void fail(const std::string& label, const std::string& what) { throw ModelError(label + ": " + what); }

bool is_type(const json& j, const char* t) { return j.is_object() && j.contains("type") && j["type"] == t; }

// Only NFC (alone or in a Sequence) and no normaliser are supported.
bool parse_normalizer(const json& n, const std::string& label) {
    if (n.is_null()) return false;
    if (is_type(n, "NFC")) return true;
    if (is_type(n, "Sequence") && n.contains("normalizers") && n["normalizers"].is_array()) {
        bool any = false;
        for (const auto& x : n["normalizers"]) any = parse_normalizer(x, label) || any;
        return any;
    }
    fail(label, "normalizer " + n.dump().substr(0, 80) + " is not supported (NFC only)");
}

void check_byte_level(const json& b, const std::string& label, bool& uses_regex) {
    if (b.contains("add_prefix_space") && b["add_prefix_space"] == true)
        fail(label, "ByteLevel add_prefix_space=true is not supported");
    uses_regex = !b.contains("use_regex") || b["use_regex"] != false;
}

// GPT-2's pattern, what ByteLevel uses when use_regex is true.
const char* kGpt2Regex = "'s|'t|'re|'ve|'m|'ll|'d| ?\\p{L}+| ?\\p{N}+| ?[^\\s\\p{L}\\p{N}]+|\\s+(?!\\S)|\\s+";

std::shared_ptr<RegexSplitter> parse_pretokenizer(const json& p, const std::string& label) {
    std::vector<json> steps;
    if (is_type(p, "Sequence") && p.contains("pretokenizers") && p["pretokenizers"].is_array())
        for (const auto& x : p["pretokenizers"]) steps.push_back(x);
    else
        steps.push_back(p);
    std::shared_ptr<RegexSplitter> split;
    bool saw_byte_level = false;
    for (const auto& s : steps) {
        if (is_type(s, "Split")) {
            if (split) fail(label, "more than one Split pre-tokenizer is not supported");
            if (!s.contains("pattern") || !s["pattern"].is_object() || !s["pattern"].contains("Regex") ||
                !s["pattern"]["Regex"].is_string())
                fail(label, "Split pre-tokenizer needs a pattern.Regex string");
            if (s.value("behavior", json("Isolated")) != "Isolated" || s.value("invert", json(false)) != false)
                fail(label, "Split pre-tokenizer: only behavior Isolated, invert false is supported");
            try {
                split = std::make_shared<RegexSplitter>(s["pattern"]["Regex"].get<std::string>());
            } catch (const ModelError& e) {
                fail(label, e.what());
            }
        } else if (is_type(s, "ByteLevel")) {
            bool uses_regex = false;
            check_byte_level(s, label, uses_regex);
            if (uses_regex) {
                if (split) fail(label, "ByteLevel use_regex after a Split is not supported");
                split = std::make_shared<RegexSplitter>(kGpt2Regex);
            }
            saw_byte_level = true;
        } else {
            fail(label, "pre_tokenizer " + s.dump().substr(0, 80) + " is not supported");
        }
    }
    if (!saw_byte_level) fail(label, "pre_tokenizer has no ByteLevel step (only byte-level BPE is supported)");
    return split;
}

}  // namespace

BpeTokenizer BpeTokenizer::from_json_text(std::string_view text, const std::string& label) {
    const json j = json::parse(text.begin(), text.end(), nullptr, false);
    if (j.is_discarded() || !j.is_object()) fail(label, "not a JSON object");
    BpeTokenizer t;
    t.nfc_ = parse_normalizer(j.value("normalizer", json()), label);
    if (!j.contains("pre_tokenizer")) fail(label, "missing pre_tokenizer");
    t.splitter_ = parse_pretokenizer(j["pre_tokenizer"], label);
    if (j.contains("decoder") && !j["decoder"].is_null() && !is_type(j["decoder"], "ByteLevel"))
        fail(label, "decoder must be ByteLevel");
    if (!j.contains("model") || !is_type(j["model"], "BPE")) fail(label, "model.type must be BPE");
    const json& m = j["model"];
    if (m.value("byte_fallback", json(false)) == true) fail(label, "BPE byte_fallback is not supported");
    if (m.contains("continuing_subword_prefix") && m["continuing_subword_prefix"].is_string() &&
        !m["continuing_subword_prefix"].get<std::string>().empty())
        fail(label, "BPE continuing_subword_prefix is not supported");
    if (m.contains("end_of_word_suffix") && m["end_of_word_suffix"].is_string() &&
        !m["end_of_word_suffix"].get<std::string>().empty())
        fail(label, "BPE end_of_word_suffix is not supported");
    t.ignore_merges_ = m.value("ignore_merges", json(false)) == true;
    if (!m.contains("vocab") || !m["vocab"].is_object()) fail(label, "model.vocab must be an object");
    int max_id = -1;
    auto check_id = [&](const json& v, const std::string& what) {
        if (!v.is_number_integer() || v.get<long long>() < 0 || v.get<long long>() > (1 << 24))
            fail(label, what + ": id must be an integer in [0, 2^24]");
        return static_cast<int>(v.get<long long>());
    };
    for (auto it = m["vocab"].begin(); it != m["vocab"].end(); ++it) {
        const int id = check_id(it.value(), "vocab '" + it.key() + "'");
        t.vocab_[it.key()] = id;
        max_id = std::max(max_id, id);
    }
    if (!m.contains("merges") || !m["merges"].is_array()) fail(label, "model.merges must be an array");
    int rank = 0;
    for (const auto& mg : m["merges"]) {
        std::string a, b;
        if (mg.is_string()) {  // older format: "a b"
            const std::string s = mg.get<std::string>();
            const auto sp = s.find(' ');
            if (sp == std::string::npos || s.find(' ', sp + 1) != std::string::npos)
                fail(label, "merge " + std::to_string(rank) + " is not 'a b'");
            a = s.substr(0, sp);
            b = s.substr(sp + 1);
        } else if (mg.is_array() && mg.size() == 2 && mg[0].is_string() && mg[1].is_string()) {
            a = mg[0].get<std::string>();
            b = mg[1].get<std::string>();
        } else {
            fail(label, "merge " + std::to_string(rank) + " is neither 'a b' nor [a, b]");
        }
        if (a.empty() || b.empty() || a.find(' ') != std::string::npos || b.find(' ') != std::string::npos)
            fail(label, "merge " + std::to_string(rank) + " has an empty side or a space");
        t.merge_rank_.emplace(a + " " + b, rank++);
    }
    if (j.contains("added_tokens") && !j["added_tokens"].is_null()) {
        if (!j["added_tokens"].is_array()) fail(label, "added_tokens must be an array");
        for (const auto& a : j["added_tokens"]) {
            if (!a.is_object() || !a.contains("id") || !a.contains("content") || !a["content"].is_string())
                fail(label, "added token needs id and content");
            AddedToken at;
            at.id = check_id(a["id"], "added token");
            at.content = a["content"].get<std::string>();
            if (at.content.empty()) fail(label, "added token " + std::to_string(at.id) + " is empty");
            at.special = a.value("special", json(false)) == true;
            max_id = std::max(max_id, at.id);
            t.added_.push_back(at);
        }
    }
    std::stable_sort(t.added_.begin(), t.added_.end(),
                     [](const AddedToken& x, const AddedToken& y) { return x.content.size() > y.content.size(); });
    t.id_to_token_.assign(static_cast<std::size_t>(max_id + 1), std::string());
    for (const auto& [s, id] : t.vocab_) t.id_to_token_[static_cast<std::size_t>(id)] = s;
    for (std::size_t i = 0; i < t.added_.size(); ++i) {
        t.id_to_token_[static_cast<std::size_t>(t.added_[i].id)] = t.added_[i].content;
        t.added_by_id_[t.added_[i].id] = i;
    }
    // Byte-level BPE can always fall back to single bytes: all 256 must be in the vocab.
    for (int b = 0; b < 256; ++b)
        if (!t.vocab_.count(byte_to_unicode(static_cast<std::uint8_t>(b))))
            fail(label, "vocab lacks the byte-level symbol of byte " + std::to_string(b));
    return t;
}

BpeTokenizer BpeTokenizer::from_file(const std::string& path) { return from_json_text(read_text_file(path), path); }

std::vector<int> BpeTokenizer::encode(std::string_view text) const {
    std::vector<int> out;
    std::size_t seg = 0, i = 0;
    while (i < text.size()) {
        const AddedToken* hit = nullptr;
        for (const auto& a : added_)  // longest first: the leftmost-longest match wins
            if (text.compare(i, a.content.size(), a.content) == 0) {
                hit = &a;
                break;
            }
        if (!hit) {
            ++i;
            continue;
        }
        if (i > seg) encode_ordinary(text.substr(seg, i - seg), out);
        out.push_back(hit->id);
        i += hit->content.size();
        seg = i;
    }
    if (seg < text.size()) encode_ordinary(text.substr(seg), out);
    return out;
}

void BpeTokenizer::encode_ordinary(std::string_view text, std::vector<int>& out) const {
    const std::string norm = nfc_ ? nfc(text) : std::string(text);
    if (!nfc_) {
        std::size_t i = 0;
        std::uint32_t cp;
        while (i < norm.size())
            if (!next_utf8(norm, i, cp)) throw ModelError("text is not valid UTF-8 (byte " + std::to_string(i) + ")");
    }
    if (splitter_) {
        for (const auto piece : splitter_->split(norm)) bpe(bytes_to_alphabet(piece), out);
    } else {
        bpe(bytes_to_alphabet(norm), out);
    }
}

void BpeTokenizer::bpe(const std::string& piece, std::vector<int>& out) const {
    if (piece.empty()) return;
    if (ignore_merges_) {
        const auto it = vocab_.find(piece);
        if (it != vocab_.end()) {
            out.push_back(it->second);
            return;
        }
    }
    std::vector<std::string> sym;
    std::size_t i = 0;
    std::uint32_t cp;
    while (i < piece.size()) {
        const std::size_t s = i;
        next_utf8(piece, i, cp);  // the alphabet's UTF-8 is always well formed
        sym.emplace_back(piece.substr(s, i - s));
    }
    // Repeatedly merge the pair of lowest rank, all its occurrences left to right (GPT-2's
    // loop; the same result as the tokenizers crate's priority queue).
    std::string key;
    while (sym.size() > 1) {
        int best = INT_MAX;
        std::size_t best_i = 0;
        for (std::size_t k = 0; k + 1 < sym.size(); ++k) {
            key.assign(sym[k]).append(" ").append(sym[k + 1]);
            const auto it = merge_rank_.find(key);
            if (it != merge_rank_.end() && it->second < best) {
                best = it->second;
                best_i = k;
            }
        }
        if (best == INT_MAX) break;
        const std::string a = sym[best_i], b = sym[best_i + 1];
        std::vector<std::string> next;
        next.reserve(sym.size());
        for (std::size_t k = 0; k < sym.size();) {
            if (k + 1 < sym.size() && sym[k] == a && sym[k + 1] == b) {
                next.push_back(a + b);
                k += 2;
            } else {
                next.push_back(std::move(sym[k]));
                ++k;
            }
        }
        sym.swap(next);
    }
    for (const auto& s : sym) {
        const auto it = vocab_.find(s);
        if (it == vocab_.end()) throw ModelError("BPE symbol '" + s + "' is not in the vocab");
        out.push_back(it->second);
    }
}

std::string BpeTokenizer::decode(const std::vector<int>& ids, bool skip_special) const {
    std::string out;
    for (const int id : ids) {
        // Ids without a token (a model's padded vocab rows) decode to nothing, as in HF.
        if (id < 0 || id > max_id()) continue;
        const auto a = added_by_id_.find(id);
        if (a != added_by_id_.end()) {
            if (!(skip_special && added_[a->second].special)) out += added_[a->second].content;
            continue;
        }
        const std::string& tok = id_to_token_[static_cast<std::size_t>(id)];
        std::size_t i = 0;
        std::uint32_t cp;
        while (i < tok.size()) {
            const std::size_t s = i;
            if (!next_utf8(tok, i, cp)) {
                out += tok[s];
                i = s + 1;
                continue;
            }
            const int b = unicode_to_byte(cp);
            if (b >= 0) out += static_cast<char>(b);
            else out.append(tok, s, i - s);
        }
    }
    return out;
}

std::optional<int> BpeTokenizer::token_id(const std::string& token) const {
    for (const auto& a : added_)
        if (a.content == token) return a.id;
    const auto it = vocab_.find(token);
    if (it == vocab_.end()) return std::nullopt;
    return it->second;
}

std::optional<std::string> BpeTokenizer::id_token(int id) const {
    if (id < 0 || id > max_id()) return std::nullopt;
    return id_to_token_[static_cast<std::size_t>(id)];
}

}  // namespace cadmate::model
