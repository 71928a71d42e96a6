// The cot driver (SPEC 3/4, paper Fig. 11/14): a turn is <description>, <constraint>,
// then one SELECTION. The selection is looked for and executed whatever else is wrong
// with the turn; every deviation is an error that makes the turn not well formed.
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

// Where the turn is: what the grammar expects next.
enum Stage { kNone = 0, kDescribed = 1, kConstrained = 2, kSelecting = 3 };

const char* expected_at(int stage) {
    switch (stage) {
        case kNone: return "<description>";
        case kDescribed: return "<constraint>";
        case kConstrained: return "'Select <|Part_N|> to assemble, ...'";
        default: return "end of turn";
    }
}

class TurnParser {
public:
    TurnParser(std::string_view s, size_t begin) : s_(s), pos_(begin), last_end_(begin), errs_(turn_.errors) {}

    ParsedTurn run(size_t bad_utf8) {
        if (bad_utf8 != npos)
            errs_.add(K::InvalidUtf8, bad_utf8,
                      "invalid UTF-8 at byte {} (found {}); reported once, the bytes are read as text",
                      bad_utf8, Quoted{s_, bad_utf8, 8});
        size_t first_content = npos;
        for (;;) {
            pos_ = skip_ws(s_, pos_);
            if (pos_ >= s_.size()) break;
            if (first_content == npos) first_content = pos_;
            const Tag tag = tag_at(s_, pos_);
            if (tag == Tag::Desc && stage_ == kNone) {
                pos_ = element(Tag::Desc, Tag::DescEnd, Tag::Cons);
                stage_ = kDescribed;
            } else if (tag == Tag::Cons && stage_ <= kDescribed) {
                if (stage_ == kNone)
                    errs_.add(K::MissingDescription, pos_, "expected <description> before <constraint>");
                pos_ = element(Tag::Cons, Tag::ConsEnd, Tag::None);
                stage_ = kConstrained;
            } else if (select_at(s_, pos_)) {
                selection();
            } else {
                stray();
            }
        }
        finish(first_content == npos ? s_.size() : first_content);
        return std::move(turn_);
    }

private:
    bool item_at(size_t i) const {
        const Tag tag = tag_at(s_, i);
        return (tag == Tag::Desc && stage_ == kNone) || (tag == Tag::Cons && stage_ <= kDescribed) ||
               select_at(s_, i);
    }

    // Text the grammar does not expect: one error for the whole run up to the next item.
    void stray() {
        size_t i = pos_ + 1;
        while (i < s_.size() && !((s_[i] == '<' || s_[i] == 'S') && item_at(i))) ++i;
        errs_.add(K::UnexpectedText, pos_, "expected {}, found {}", expected_at(stage_),
                  Quoted{s_, pos_, 40, false, i});
        pos_ = i;
    }

    // <open> TEXT <close> at pos_; returns where parsing goes on. TEXT may hold any bytes
    // but the grammar's tags: those are NestedTag (and read as text), except `terminator`
    // (the next element's open tag), which ends an unclosed element. An element still open
    // at the end of the turn hides the rest of the turn, so parsing goes back to the first
    // Select in its TEXT: a forgotten </constraint> does not lose the selection.
    size_t element(Tag open, Tag close, Tag terminator) {
        const size_t open_at = pos_;
        size_t first_select = npos;
        std::vector<size_t> deferred;  // NestedTag offsets after first_select: kept only if closed
        size_t deferred_dropped = 0;
        size_t i = pos_ + tag_len(open);
        size_t stop = s_.size();
        bool closed = false;
        while (i < s_.size()) {
            const char c = s_[i];
            if (c == 'S' && first_select == npos && select_at(s_, i)) {
                first_select = i;
                i += kSelect.size();
                continue;
            }
            if (c != '<') {
                ++i;
                continue;
            }
            const Tag tag = tag_at(s_, i);
            if (tag == Tag::None) {
                ++i;
                continue;
            }
            if (tag == close) {
                closed = true;
                stop = i;
                break;
            }
            if (tag == terminator) {
                stop = i;
                break;
            }
            if (first_select == npos) {
                nested(i, tag, open);
            } else if (deferred.size() < kMaxErrors) {
                deferred.push_back(i);
            } else {
                ++deferred_dropped;
            }
            i += tag_len(tag);
        }
        const bool recover = !closed && stop == s_.size() && first_select != npos;
        if (!recover) {
            for (size_t at : deferred) nested(at, tag_at(s_, at), open);
            errs_.count_dropped(deferred.empty() ? 0 : deferred.back(), deferred_dropped);
        }
        if (closed) {
            last_end_ = stop + tag_len(close);
            return last_end_;
        }
        errs_.add(K::UnclosedTag, open_at, "{} is not closed: expected {}, found {}", tag_text(open),
                  tag_text(close), Quoted{s_, stop});
        last_end_ = recover ? first_select : stop;
        return last_end_;
    }

    void nested(size_t at, Tag tag, Tag inside) {
        errs_.add(K::NestedTag, at, "{} inside {}: tags of the grammar are not allowed in its text",
                  tag_text(tag), tag_text(inside));
    }

    void selection() {
        const size_t at = pos_;
        if (stage_ < kSelecting) {
            if (stage_ == kNone)
                errs_.add(K::MissingDescription, at, "expected <description> before 'Select'");
            if (stage_ <= kDescribed)
                errs_.add(K::MissingConstraint, at, "expected <constraint> before 'Select'");
            stage_ = kSelecting;
        }
        SelectionParse sel = parse_selection(s_, at, errs_);
        if (!sel.ok) {
            pos_ = skip_selection_debris(s_, sel.resume, [&](size_t i) { return select_at(s_, i); });
            return;
        }
        pos_ = sel.resume;
        if (turn_.has_selection) {
            errs_.add(K::MultipleSelections, at,
                      "a second selection (<|{}|>) in one turn: only the first (<|{}|>) is executed",
                      sel.part_id, turn_.part_id);
            return;
        }
        turn_.has_selection = true;
        turn_.part_id = std::move(sel.part_id);
        turn_.actions = std::move(sel.actions);
    }

    void finish(size_t first_content) {
        if (stage_ == kNone) {
            errs_.add(K::MissingDescription, first_content, "expected <description>, found {}",
                      Quoted{s_, first_content});
            errs_.add(K::MissingConstraint, first_content, "expected <constraint> after the description");
        } else if (stage_ == kDescribed) {
            errs_.add(K::MissingConstraint, last_end_, "expected <constraint> after </description>, found {}",
                      Quoted{s_, skip_ws(s_, last_end_)});
        }
        if (stage_ < kSelecting)
            errs_.add(K::NoSelection, last_end_,
                      "no selection in the turn: expected 'Select <|Part_N|> to assemble, "
                      "<|begin_of_action|>...<|end_of_action|>'");
        errs_.finish();
        turn_.well_formed = turn_.errors.empty();
    }

    std::string_view s_;
    size_t pos_;
    size_t last_end_;  // end of the last element parsed: where a missing one was expected
    int stage_ = kNone;
    ParsedTurn turn_;
    ErrorSink errs_;
};

constexpr std::string_view kDescOpen = "<description>";

}  // namespace

ParsedTurn parse_cot_turn(std::string_view text) {
    return TurnParser(text, 0).run(first_invalid_utf8(text));
}

ParsedResponse parse_cot(const std::vector<std::string>& turns) {
    ParsedResponse r;
    r.mode = ResponseMode::Cot;
    r.turns.reserve(turns.size());
    for (const auto& t : turns) r.turns.push_back(parse_cot_turn(t));
    return r;
}

// Turns start at every "<description>" (so descriptions cannot nest here: an inner one
// starts the next turn and leaves the outer unclosed). Offsets are into the whole text.
ParsedResponse parse_cot_text(std::string_view text) {
    ParsedResponse r;
    r.mode = ResponseMode::Cot;
    ErrorSink resp(r.errors);
    const size_t bad = first_invalid_utf8(text);
    size_t start = text.find(kDescOpen);
    const size_t preamble_end = start == npos ? text.size() : start;
    if (bad < preamble_end)
        resp.add(K::InvalidUtf8, bad, "invalid UTF-8 at byte {} (found {}); reported once, the bytes are read as text",
                 bad, Quoted{text, bad, 8});
    const size_t first = skip_ws(text, 0);
    if (first < preamble_end)
        resp.add(K::UnexpectedText, first, "expected <description> starting a turn, found {}",
                 Quoted{text, first, 40, false, preamble_end});
    while (start != npos) {
        if (r.turns.size() == kMaxTurns) {
            resp.add_always(K::TooManyTurns, start, "more than {} turns: the rest of the text is not parsed", kMaxTurns);
            if (bad != npos && bad >= start)
                resp.add(K::InvalidUtf8, bad, "invalid UTF-8 at byte {} (found {}); reported once, the bytes are read as text",
                         bad, Quoted{text, bad, 8});
            break;
        }
        const size_t next = text.find(kDescOpen, start + kDescOpen.size());
        const std::string_view turn = text.substr(0, next == npos ? text.size() : next);
        const size_t turn_bad = (bad != npos && bad >= start && bad < turn.size()) ? bad : npos;
        r.turns.push_back(TurnParser(turn, start).run(turn_bad));
        start = next;
    }
    resp.finish();
    return r;
}

}  // namespace cadmate
