// libFuzzer target for the tokenizer: an even first byte makes the rest a tokenizer.json
// (loaded, then used on a fixed text); an odd one makes it text for a small built-in
// byte-level BPE, where a successful encode must decode back to the NFC of the text. A
// ModelError is the expected answer to bad input; anything else is a bug.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string>

#include "model/common/model_error.hpp"
#include "model/tokenizer/bpe_tokenizer.hpp"
#include "model/tokenizer/byte_level.hpp"
#include "model/tokenizer/normalize.hpp"

namespace {

const cadmate::model::BpeTokenizer& toy() {
    static const cadmate::model::BpeTokenizer tok = [] {
        std::string vocab;
        for (int b = 0; b < 256; ++b) {
            std::string s = cadmate::model::byte_to_unicode(static_cast<std::uint8_t>(b));
            if (s == "\"" || s == "\\") s = "\\" + s;
            vocab += "\"" + s + "\":" + std::to_string(b) + ",";
        }
        vocab += "\"ab\":256,\"\xc4\xa0" "a\":257,\"\xc4\xa0\xc4\xa0\":258";
        const std::string json =
            R"({"normalizer":{"type":"NFC"},"pre_tokenizer":{"type":"Sequence","pretokenizers":[)"
            R"({"type":"Split","pattern":{"Regex":"(?i:'s|'t|'re|'ve|'m|'ll|'d)|[^\\r\\n\\p{L}\\p{N}]?\\p{L}+|\\p{N}| ?[^\\s\\p{L}\\p{N}]+[\\r\\n]*|\\s*[\\r\\n]+|\\s+(?!\\S)|\\s+"},"behavior":"Isolated","invert":false},)"
            R"({"type":"ByteLevel","add_prefix_space":false,"use_regex":false}]},"decoder":{"type":"ByteLevel"},)"
            R"("model":{"type":"BPE","vocab":{)" + vocab + R"(},"merges":["a b","Ġ a","Ġ Ġ"]},)"
            R"("added_tokens":[{"id":300,"content":"<|im_end|>","special":true}]})";
        return cadmate::model::BpeTokenizer::from_json_text(json, "toy");
    }();
    return tok;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size < 1) return 0;
    const std::string rest(reinterpret_cast<const char*>(data) + 1, size - 1);
    try {
        if (data[0] % 2 == 0) {
            const auto tok = cadmate::model::BpeTokenizer::from_json_text(rest, "fuzz");
            const auto ids = tok.encode("Hello, world! 123 <|im_end|> caf\u00e9");
            tok.decode(ids);
        } else {
            const auto ids = toy().encode(rest);
            const std::string back = toy().decode(ids);
            if (rest.find('<') == std::string::npos && back != cadmate::model::nfc(rest)) std::abort();
        }
    } catch (const cadmate::model::ModelError&) {
    }
    return 0;
}
