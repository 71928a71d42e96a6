// SELECTION of the action language: Select <|Part_N|> to assemble, <|begin_of_action|>
// [six numbers], ... <|end_of_action|>. Shared by the cot and plain drivers.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "core/pose.hpp"
#include "parse/error_sink.hpp"

namespace cadmate::parse_detail {

struct SelectionParse {
    bool ok = false;              // the selection parsed: it is executable
    size_t resume = 0;            // ok: just past <|end_of_action|>; else where parsing stopped
    std::string part_id;          // "Part_N", iff ok
    std::vector<Action> actions;  // >= 1, iff ok
};

// s[pos] starts the Select keyword (select_at). Reports into errs: the one error that
// stopped the selection, or the tolerated MissingToAssemble of Fig. 11's short form.
SelectionParse parse_selection(std::string_view s, size_t pos, ErrorSink& errs);

// After a selection that failed at `from`: the rest of it is not reported again as
// UnexpectedText. Skips to just past the next <|end_of_action|>, or to the first position
// where stop(i) holds (a token the driver handles), whichever comes first.
template <class Stop>
size_t skip_selection_debris(std::string_view s, size_t from, Stop&& stop);

}  // namespace cadmate::parse_detail

#include "parse/scan_tokens.hpp"

namespace cadmate::parse_detail {

template <class Stop>
size_t skip_selection_debris(std::string_view s, size_t from, Stop&& stop) {
    for (size_t i = from; i < s.size(); ++i) {
        const char c = s[i];
        if (c != '<' && c != 'S') continue;
        if (stop(i)) return i;
        if (c == '<' && tag_at(s, i) == Tag::EndAct) return i + tag_len(Tag::EndAct);
    }
    return s.size();
}

}  // namespace cadmate::parse_detail
