#include "parse/selection_parser.hpp"

#include "parse/scan_tokens.hpp"
#include "parse/scan_util.hpp"

namespace cadmate::parse_detail {
namespace {

using K = ParseErrorKind;
constexpr size_t kMaxPartDigits = 9;  // N fits an int: part_number never overflows

// Parses "<|Part_N|>" at p; on success sets id and returns the offset after "|>".
bool parse_part_tag(std::string_view s, size_t p, std::string& id, size_t& after, ErrorSink& errs) {
    if (!s.substr(p).starts_with(kPartOpen)) {
        errs.add(K::BadPartTag, p, "expected '<|Part_N|>' after 'Select', found {}", Quoted{s, p});
        after = p;
        return false;
    }
    const size_t d = p + kPartOpen.size();
    size_t e = d;
    while (e < s.size() && is_digit(static_cast<unsigned char>(s[e]))) ++e;
    if (e == d) {
        errs.add(K::BadPartTag, p, "expected digits after '<|Part_', found {}", Quoted{s, d});
        after = d;
        return false;
    }
    if (e - d > kMaxPartDigits) {
        errs.add(K::BadPartTag, p, "part number has {} digits, at most {} allowed: found {}", e - d,
                 kMaxPartDigits, Quoted{s, p});
        after = e;
        return false;
    }
    if (!s.substr(e).starts_with("|>")) {
        errs.add(K::BadPartTag, p, "expected '|>' closing '<|Part_{}', found {}", s.substr(d, e - d),
                 Quoted{s, e});
        after = e;
        return false;
    }
    id.assign("Part_");
    id.append(s.substr(d, e - d));
    after = e + 2;
    return true;
}

// "to assemble ," then <|begin_of_action|>. Fig. 11 of the paper writes the short form
// "Select <|Part_X|>," : a missing phrase or comma directly followed by the begin tag is
// reported (MissingToAssemble) but tolerated; any other text there stops the selection.
bool parse_to_assemble(std::string_view s, size_t p, const std::string& id, size_t& after,
                       ErrorSink& errs) {
    size_t q = p;
    bool phrase = false, comma = false;
    if (s.substr(q).starts_with("to")) {
        const size_t r = skip_ws(s, q + 2);
        if (s.substr(r).starts_with("assemble")) {
            q = r + 8;
            phrase = true;
        }
    }
    q = skip_ws(s, q);
    if (q < s.size() && s[q] == ',') {
        comma = true;
        q = skip_ws(s, q + 1);
    }
    if (tag_at(s, q) == Tag::BeginAct) {
        if (!phrase)
            errs.add(K::MissingToAssemble, p, "expected 'to assemble,' after <|{}|>, found {}", id,
                     Quoted{s, p});
        else if (!comma)
            errs.add(K::MissingToAssemble, p, "expected ',' after 'to assemble' (<|{}|>), found {}", id,
                     Quoted{s, q});
        after = q + tag_len(Tag::BeginAct);
        return true;
    }
    if (q < s.size() && s[q] == '[') {
        errs.add(K::MissingBeginAction, q, "expected <|begin_of_action|> before the first action, found {}",
                 Quoted{s, q});
    } else if (!phrase) {
        errs.add(K::MissingToAssemble, p, "expected 'to assemble,' after <|{}|>, found {}", id,
                 Quoted{s, p});
    } else if (!comma) {
        errs.add(K::MissingToAssemble, q, "expected ',' after 'to assemble' (<|{}|>), found {}", id,
                 Quoted{s, q});
    } else {
        errs.add(K::MissingBeginAction, q, "expected <|begin_of_action|> after 'to assemble,', found {}",
                 Quoted{s, q});
    }
    after = q;
    return false;
}

// "[n, n, n, n, n, n]" at p (s[p] == '['), action number k (1-based).
bool parse_action(std::string_view s, size_t p, size_t k, Action& a, size_t& after, ErrorSink& errs) {
    size_t q = skip_ws(s, p + 1);
    size_t count = 0;
    if (q < s.size() && s[q] == ']') {
        errs.add(K::WrongArity, p, "action {} has 0 numbers, expected 6: found {}", k, Quoted{s, p});
        after = q + 1;
        return false;
    }
    for (;;) {
        const NumberScan num = scan_number(s, q);
        if (num.status == NumberScan::Bad) {
            errs.add(K::BadNumber, q, "action {}, number {}: expected a decimal number, found {}", k,
                     count + 1, Quoted{s, q, 40, true});
            after = q;
            return false;
        }
        if (num.status == NumberScan::OutOfRange) {
            errs.add(K::NumberOutOfRange, q, "action {}, number {}: {} {}, expected |x| <= 1e4", k,
                     count + 1, Quoted{s, q, 40, true},
                     num.overflow ? "overflows a double" : "is out of range");
            after = q;
            return false;
        }
        if (count < 6) a[count] = num.value;
        ++count;
        q = skip_ws(s, num.end);
        if (q < s.size() && s[q] == ',') {
            q = skip_ws(s, q + 1);
            if (q < s.size() && s[q] == ']') {
                errs.add(K::BadAction, q, "action {}: expected a number after ',', found ']'", k);
                after = q;
                return false;
            }
            continue;
        }
        if (q < s.size() && s[q] == ']') break;
        errs.add(K::BadAction, q, "action {}: expected ',' or ']' after number {}, found {}", k, count,
                 Quoted{s, q});
        after = q;
        return false;
    }
    after = q + 1;
    if (count != 6) {
        errs.add(K::WrongArity, p, "action {} has {} numbers, expected 6", k, count);
        return false;
    }
    return true;
}

}  // namespace

SelectionParse parse_selection(std::string_view s, size_t pos, ErrorSink& errs) {
    SelectionParse r;
    size_t p = skip_ws(s, pos + kSelect.size());
    size_t after = p;
    if (!parse_part_tag(s, p, r.part_id, after, errs)) {
        r.resume = after;
        return r;
    }
    p = skip_ws(s, after);
    if (!parse_to_assemble(s, p, r.part_id, after, errs)) {
        r.resume = after;
        return r;
    }
    const size_t begin_tag = after - tag_len(Tag::BeginAct);
    p = skip_ws(s, after);
    if (tag_at(s, p) == Tag::EndAct) {
        errs.add(K::EmptyTrajectory, begin_tag,
                 "<|begin_of_action|> is followed by <|end_of_action|>: expected at least one action");
        r.resume = p;
        return r;
    }
    for (size_t k = 1;; ++k) {
        if (p >= s.size() || s[p] != '[') {
            errs.add(K::BadAction, p, "expected '[' starting action {}, found {}", k, Quoted{s, p});
            r.resume = p;
            return r;
        }
        Action a{};
        if (!parse_action(s, p, k, a, after, errs)) {
            r.resume = after;
            return r;
        }
        r.actions.push_back(a);
        p = skip_ws(s, after);
        if (tag_at(s, p) == Tag::EndAct) {
            r.ok = true;
            r.resume = p + tag_len(Tag::EndAct);
            return r;
        }
        if (p < s.size() && s[p] == ',') {
            p = skip_ws(s, p + 1);
            if (tag_at(s, p) == Tag::EndAct) {
                errs.add(K::BadAction, p, "trailing ',' after action {}: expected '[' of action {}, found {}",
                         k, k + 1, Quoted{s, p});
                r.resume = p;
                return r;
            }
            continue;
        }
        if (p < s.size() && s[p] == '[') {
            errs.add(K::BadAction, p, "expected ',' between action {} and action {}, found {}", k, k + 1,
                     Quoted{s, p});
        } else {
            errs.add(K::MissingEndAction, p, "expected ',' or '<|end_of_action|>' after action {}, found {}",
                     k, Quoted{s, p});
        }
        r.resume = p;
        return r;
    }
}

}  // namespace cadmate::parse_detail
