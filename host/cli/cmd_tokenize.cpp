// `cadmate tokenize --tokenizer tokenizer.json (--text T | --file F)`: the token ids of a
// text as one JSON array on stdout (SPEC 11), for checking a tokenizer against HF's.
#include <nlohmann/json.hpp>

#include <iostream>

#include "cli/commands.hpp"
#include "model/checkpoint/read_text.hpp"
#include "model/tokenizer/bpe_tokenizer.hpp"

namespace cadmate::cli {

Runner add_tokenize(CLI::App& app) {
    struct Opts {
        std::string tokenizer, text, file;
    };
    auto o = std::make_shared<Opts>();
    app.add_option("--tokenizer", o->tokenizer, "tokenizer.json (Hugging Face)")->required();
    auto* t = app.add_option("--text", o->text, "text to encode (special tokens are recognised)");
    auto* f = app.add_option("--file", o->file, "file whose bytes are encoded");
    t->excludes(f);
    f->excludes(t);
    return [o, t, f]() {
        if (!*t && !*f) {
            std::cerr << "tokenize: give --text or --file\n";
            return kExitUsage;
        }
        const auto tok = model::BpeTokenizer::from_file(o->tokenizer);
        const std::string text = *f ? model::read_text_file(o->file) : o->text;
        std::cout << nlohmann::json(tok.encode(text)).dump() << "\n";
        return kExitOk;
    };
}

}  // namespace cadmate::cli
