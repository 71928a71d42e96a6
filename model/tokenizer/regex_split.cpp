#include "model/tokenizer/regex_split.hpp"

#define PCRE2_CODE_UNIT_WIDTH 8
#include <pcre2.h>

#include "model/common/model_error.hpp"

namespace cadmate::model {

struct RegexSplitter::Impl {
    pcre2_code* code = nullptr;
};

RegexSplitter::RegexSplitter(const std::string& pattern) : impl_(std::make_unique<Impl>()) {
    int err = 0;
    PCRE2_SIZE err_off = 0;
    impl_->code = pcre2_compile(reinterpret_cast<PCRE2_SPTR>(pattern.data()), pattern.size(),
                                PCRE2_UTF | PCRE2_UCP, &err, &err_off, nullptr);
    if (!impl_->code) {
        PCRE2_UCHAR msg[256];
        pcre2_get_error_message(err, msg, sizeof msg);
        throw ModelError("pre-tokenizer regex does not compile at offset " + std::to_string(err_off) + ": " +
                         reinterpret_cast<const char*>(msg));
    }
    pcre2_jit_compile(impl_->code, PCRE2_JIT_COMPLETE);  // optional speed-up; the interpreter is the fallback
}

RegexSplitter::~RegexSplitter() {
    if (impl_ && impl_->code) pcre2_code_free(impl_->code);
}

std::vector<std::string_view> RegexSplitter::split(std::string_view text) const {
    std::vector<std::string_view> out;
    pcre2_match_data* md = pcre2_match_data_create_from_pattern(impl_->code, nullptr);
    if (!md) throw ModelError("pcre2: out of memory");
    const auto* subject = reinterpret_cast<PCRE2_SPTR>(text.data());
    std::size_t pos = 0, gap = 0;
    while (pos <= text.size()) {
        const int rc = pcre2_match(impl_->code, subject, text.size(), pos, 0, md, nullptr);
        if (rc == PCRE2_ERROR_NOMATCH) break;
        if (rc < 0) {
            pcre2_match_data_free(md);
            throw ModelError("pre-tokenizer regex failed at byte " + std::to_string(pos) + " (pcre2 error " +
                             std::to_string(rc) + ")");
        }
        const PCRE2_SIZE* ov = pcre2_get_ovector_pointer(md);
        const std::size_t s = ov[0], e = ov[1];
        if (e == s) {  // empty match: not a piece; step over one code point
            if (s >= text.size()) break;
            pos = s + 1;
            while (pos < text.size() && (static_cast<unsigned char>(text[pos]) & 0xC0) == 0x80) ++pos;
            continue;
        }
        if (s > gap) out.push_back(text.substr(gap, s - gap));
        out.push_back(text.substr(s, e - s));
        gap = pos = e;
    }
    if (gap < text.size()) out.push_back(text.substr(gap));
    pcre2_match_data_free(md);
    return out;
}

}  // namespace cadmate::model
