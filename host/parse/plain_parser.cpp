// The plain driver (SPEC 3/4, paper Fig. 13): <trajectory> SELECTION </trajectory> blocks.
// Each block is one ParsedTurn; text between blocks is a response-level error (one per
// contiguous run), defects inside a block are the block's errors.
#include <utility>

#include "parse/action_parser.hpp"
#include "parse/error_sink.hpp"
#include "parse/scan_tokens.hpp"
#include "parse/scan_util.hpp"
#include "parse/selection_parser.hpp"

namespace cadmate {
namespace {

using namespace parse_detail;
using K = ParseErrorKind;

class BlockParser {
public:
    BlockParser(std::string_view s, size_t open_at) : s_(s), open_at_(open_at), errs_(turn_.errors) {}

    // Parses the block opened at open_at; returns where the response goes on.
    size_t run() {
        size_t p = open_at_ + tag_len(Tag::Traj);
        bool attempted = false;
        for (;;) {
            p = skip_ws(s_, p);
            if (p >= s_.size()) {
                unclosed(p);
                break;
            }
            const Tag tag = tag_at(s_, p);
            if (tag == Tag::TrajEnd) {
                p += tag_len(Tag::TrajEnd);
                break;
            }
            if (tag == Tag::Traj) {
                // Before any selection a second open tag is nesting; after one it starts
                // the next block and this one was left open.
                if (attempted) {
                    unclosed(p);
                    break;
                }
                errs_.add(K::NestedTag, p, "<trajectory> inside the <trajectory> opened at byte {}", open_at_);
                p += tag_len(Tag::Traj);
                continue;
            }
            if (select_at(s_, p)) {
                p = selection(p);
                attempted = true;
                continue;
            }
            size_t e = p + 1;
            while (e < s_.size() && !((s_[e] == '<' || s_[e] == 'S') && stop_at(e))) ++e;
            errs_.add(K::UnexpectedText, p, "expected {} in <trajectory>, found {}",
                      attempted ? "</trajectory>" : "'Select <|Part_N|> to assemble, ...'",
                      Quoted{s_, p, 40, false, e});
            p = e;
        }
        if (!attempted)
            errs_.add(K::NoSelection, open_at_,
                      "<trajectory> block without a selection: expected 'Select <|Part_N|> to assemble, "
                      "<|begin_of_action|>...<|end_of_action|>'");
        errs_.finish();
        turn_.well_formed = turn_.errors.empty();
        return p;
    }

    ParsedTurn take() { return std::move(turn_); }

private:
    bool stop_at(size_t i) const {
        const Tag tag = tag_at(s_, i);
        return tag == Tag::Traj || tag == Tag::TrajEnd || select_at(s_, i);
    }

    void unclosed(size_t at) {
        errs_.add(K::UnclosedTag, open_at_, "<trajectory> is not closed: expected </trajectory>, found {}",
                  Quoted{s_, at});
    }

    size_t selection(size_t at) {
        SelectionParse sel = parse_selection(s_, at, errs_);
        if (!sel.ok) return skip_selection_debris(s_, sel.resume, [&](size_t i) { return stop_at(i); });
        if (turn_.has_selection) {
            errs_.add(K::MultipleSelections, at,
                      "a second selection (<|{}|>) in one block: only the first (<|{}|>) is executed",
                      sel.part_id, turn_.part_id);
        } else {
            turn_.has_selection = true;
            turn_.part_id = std::move(sel.part_id);
            turn_.actions = std::move(sel.actions);
        }
        return sel.resume;
    }

    std::string_view s_;
    size_t open_at_;
    ParsedTurn turn_;
    ErrorSink errs_;
};

}  // namespace

ParsedResponse parse_plain(std::string_view text) {
    ParsedResponse r;
    r.mode = ResponseMode::Plain;
    ErrorSink resp(r.errors);
    const size_t bad = first_invalid_utf8(text);
    if (bad != npos)
        resp.add(K::InvalidUtf8, bad, "invalid UTF-8 at byte {} (found {}); reported once, the bytes are read as text",
                 bad, Quoted{text, bad, 8});
    constexpr std::string_view kOpen = "<trajectory>";
    size_t p = 0;
    for (;;) {
        p = skip_ws(text, p);
        if (p >= text.size()) break;
        if (tag_at(text, p) == Tag::Traj) {
            if (r.turns.size() == kMaxTurns) {
                resp.add_always(K::TooManyTurns, p, "more than {} <trajectory> blocks: the rest of the response is not parsed",
                         kMaxTurns);
                break;
            }
            BlockParser block(text, p);
            p = block.run();
            r.turns.push_back(block.take());
            continue;
        }
        const size_t next = text.find(kOpen, p + 1);
        const size_t e = next == npos ? text.size() : next;
        resp.add(K::UnexpectedText, p, "expected <trajectory> or the end of the response, found {}",
                 Quoted{text, p, 40, false, e});
        p = e;
    }
    resp.finish();
    return r;
}

}  // namespace cadmate
