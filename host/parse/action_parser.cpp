// Names of the parse errors and the part-id helper; the drivers are cot_parser.cpp and
// plain_parser.cpp, the shared selection grammar selection_parser.cpp.
#include "parse/action_parser.hpp"

#include "parse/scan_util.hpp"

namespace cadmate {

const char* error_kind_name(ParseErrorKind k) {
    switch (k) {
        case ParseErrorKind::MissingDescription: return "missing_description";
        case ParseErrorKind::MissingConstraint: return "missing_constraint";
        case ParseErrorKind::UnclosedTag: return "unclosed_tag";
        case ParseErrorKind::NestedTag: return "nested_tag";
        case ParseErrorKind::NoSelection: return "no_selection";
        case ParseErrorKind::BadPartTag: return "bad_part_tag";
        case ParseErrorKind::MissingToAssemble: return "missing_to_assemble";
        case ParseErrorKind::MissingBeginAction: return "missing_begin_action";
        case ParseErrorKind::MissingEndAction: return "missing_end_action";
        case ParseErrorKind::EmptyTrajectory: return "empty_trajectory";
        case ParseErrorKind::BadAction: return "bad_action";
        case ParseErrorKind::WrongArity: return "wrong_arity";
        case ParseErrorKind::BadNumber: return "bad_number";
        case ParseErrorKind::NumberOutOfRange: return "number_out_of_range";
        case ParseErrorKind::MultipleSelections: return "multiple_selections";
        case ParseErrorKind::UnexpectedText: return "unexpected_text";
        case ParseErrorKind::InvalidUtf8: return "invalid_utf8";
        case ParseErrorKind::TooManyErrors: return "too_many_errors";
        case ParseErrorKind::TooManyTurns: return "too_many_turns";
    }
    return "unknown_error";
}

long part_number(std::string_view part_id) {
    constexpr std::string_view kPrefix = "Part_";
    if (!part_id.starts_with(kPrefix)) return -1;
    const std::string_view digits = part_id.substr(kPrefix.size());
    if (digits.empty() || digits.size() > 9) return -1;  // the parser's limit for N
    long n = 0;
    for (char c : digits) {
        if (!parse_detail::is_digit(static_cast<unsigned char>(c))) return -1;
        n = n * 10 + (c - '0');
    }
    return n;
}

}  // namespace cadmate
