// Collects the parser's errors for one turn, block or response. At most kMaxErrors are
// kept (garbage input must not cost memory per byte); the rest are counted and summed up
// in one TooManyErrors entry, so a capped list still says that more went wrong.
// kMaxTurns bounds the turns (cot text) and blocks (plain) of one response the same way:
// no assembly has thousands of parts, and 10 MB of "<trajectory>" must not become
// hundreds of megabytes of results.
#pragma once

#include <fmt/format.h>

#include <algorithm>
#include <utility>
#include <vector>

#include "parse/action_parser.hpp"

namespace cadmate::parse_detail {

inline constexpr size_t kMaxErrors = 32;
inline constexpr size_t kMaxTurns = 4096;

class ErrorSink {
public:
    explicit ErrorSink(std::vector<ParseError>& out) : out_(out) {}

    bool full() const { return out_.size() >= kMaxErrors; }

    // The message is formatted only if the error is kept.
    template <class... A>
    void add(ParseErrorKind kind, size_t offset, fmt::format_string<A...> f, A&&... args) {
        if (full()) {
            count_dropped(offset, 1);
            return;
        }
        out_.push_back({kind, offset, fmt::format(f, std::forward<A>(args)...)});
    }

    // For the one error that must survive the cap (TooManyTurns: the response was cut).
    template <class... A>
    void add_always(ParseErrorKind kind, size_t offset, fmt::format_string<A...> f, A&&... args) {
        out_.push_back({kind, offset, fmt::format(f, std::forward<A>(args)...)});
    }

    void count_dropped(size_t offset, size_t count) {
        if (count == 0) return;
        if (dropped_ == 0) first_dropped_ = offset;
        dropped_ += count;
    }

    // Orders the errors by offset (scan order is nearly that already) and appends the
    // summary of dropped ones last.
    void finish() {
        std::stable_sort(out_.begin(), out_.end(),
                         [](const ParseError& a, const ParseError& b) { return a.offset < b.offset; });
        if (dropped_ > 0)
            out_.push_back({ParseErrorKind::TooManyErrors, first_dropped_,
                            fmt::format("{} more errors not listed (at most {} are kept)", dropped_,
                                        kMaxErrors)});
    }

private:
    std::vector<ParseError>& out_;
    size_t dropped_ = 0;
    size_t first_dropped_ = 0;
};

}  // namespace cadmate::parse_detail
