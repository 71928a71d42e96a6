// libFuzzer target for the action-language parser (docs/action-language.md, "Fuzzing").
// The first byte picks the entry point (% 3: cot turn, cot text, plain); the rest is the
// model output. Any violated invariant traps, so ASan/UBSan and the invariants are checked
// together:
//   - every action has six finite numbers with |x| <= 1e4;
//   - has_selection implies part_id "Part_<1-9 digits>" and >= 1 action; no selection
//     implies no part and no actions;
//   - well_formed iff no errors; at most 33 errors per turn, 34 per response (the cap's
//     summary plus TooManyTurns), 4096 turns per response;
//   - every error offset <= input size; every message non-empty, valid UTF-8, no control
//     bytes;
//   - a cot text that is one turn starting at <description> parses as parse_cot_turn does.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

#include "parse/action_parser.hpp"
#include "../utf8_check.hpp"

using namespace cadmate;

namespace {

using cadmate::testing_util::valid_utf8;

void check(bool ok) {
    if (!ok) __builtin_trap();
}


void check_errors(const std::vector<ParseError>& errs, size_t n, size_t max_errors) {
    check(errs.size() <= max_errors);
    for (const ParseError& e : errs) {
        check(e.offset <= n);
        check(!e.message.empty());
        check(valid_utf8(e.message));
        for (unsigned char c : e.message) check(c >= 0x20 && c != 0x7F);
        check(error_kind_name(e.kind) != nullptr);
    }
}

void check_part_id(const std::string& id) {
    check(id.size() > 5 && id.size() <= 14 && id.compare(0, 5, "Part_") == 0);
    for (size_t i = 5; i < id.size(); ++i) check(id[i] >= '0' && id[i] <= '9');
    check(part_number(id) >= 0);
}

void check_turn(const ParsedTurn& t, size_t n) {
    check(t.well_formed == t.errors.empty());
    if (t.has_selection) {
        check_part_id(t.part_id);
        check(!t.actions.empty());
    } else {
        check(t.part_id.empty() && t.actions.empty() && !t.well_formed);
    }
    for (const Action& a : t.actions)
        for (double x : a) check(std::isfinite(x) && std::fabs(x) <= 1e4);
    check_errors(t.errors, n, 33);
}

void check_response(const ParsedResponse& r, size_t n) {
    check(r.turns.size() <= 4096);
    for (const ParsedTurn& t : r.turns) check_turn(t, n);
    check_errors(r.errors, n, 34);
}

bool same(const ParsedTurn& a, const ParsedTurn& b) {
    if (a.has_selection != b.has_selection || a.well_formed != b.well_formed || a.part_id != b.part_id ||
        a.actions != b.actions || a.errors.size() != b.errors.size())
        return false;
    for (size_t i = 0; i < a.errors.size(); ++i)
        if (a.errors[i].kind != b.errors[i].kind || a.errors[i].offset != b.errors[i].offset ||
            a.errors[i].message != b.errors[i].message)
            return false;
    return true;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size == 0) return 0;
    const std::string_view text(reinterpret_cast<const char*>(data) + 1, size - 1);
    switch (data[0] % 3) {
        case 0: {
            const ParsedTurn t = parse_cot_turn(text);
            check_turn(t, text.size());
            constexpr std::string_view kDesc = "<description>";
            if (text.substr(0, kDesc.size()) == kDesc && text.find(kDesc, 1) == std::string_view::npos) {
                const ParsedResponse r = parse_cot_text(text);
                check(r.turns.size() == 1 && r.errors.empty() && same(r.turns[0], t));
            }
            break;
        }
        case 1: check_response(parse_cot_text(text), text.size()); break;
        default: check_response(parse_plain(text), text.size()); break;
    }
    return 0;
}
