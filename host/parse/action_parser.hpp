// The action language of SPEC 3: a total, linear-time parser for model output.
//
// cot turn   := ws <description> TEXT </description> ws <constraint> TEXT </constraint> ws SELECTION ws
// cot text   := PREAMBLE ( cot turn )*   (a turn starts at every "<description>"; PREAMBLE is ws)
// plain      := ws ( <trajectory> ws SELECTION ws </trajectory> ws )*
// SELECTION  := Select ws <|Part_N|> ws to ws assemble ws , ws <|begin_of_action|> ws
//               ACTION ( ws , ws ACTION )* ws <|end_of_action|>
// ACTION     := [ ws NUM ws , ws NUM ws , ... (exactly six) ws ]
// NUM        := [+-]? ( DIGITS ( . DIGITS? )? | . DIGITS ) ( [eE] [+-]? DIGITS )?, finite, |x| <= 1e4
// N          := 1 to 9 ASCII digits, leading zeros kept (part_id is the literal "Part_N")
// (ws = any run of ASCII whitespace, possibly empty; TEXT = any bytes without a tag of the grammar;
//  tags, "Select", "to assemble" are exact and case-sensitive; "Select" is a whole word)
//
// Decisions (docs/action-language.md has the full list with examples):
// - A turn (cot) or block (plain) is executable (has_selection) iff a SELECTION in it parses,
//   whatever else is wrong around it; well_formed iff it has no error at all.
// - Only the first selection that parses is executed; a later one is MultipleSelections.
//   A failed selection reports the error that stopped it and the parser looks for the next.
// - Fig. 11's short form "Select <|Part_N|>, <|begin_of_action|>" (phrase or comma missing
//   right before the begin tag) is MissingToAssemble but still executed; other text there
//   (a misspelt phrase) stops the selection.
// - An unclosed <description> ends at <constraint>; an element still open at the end of the
//   turn is re-read from the first "Select" in its TEXT (a lost </constraint> loses nothing).
// - A <trajectory> inside a block before its selection is NestedTag; after it, it starts the
//   next block (the first one is UnclosedTag). Unclosed/inner defects are block errors;
//   text between blocks is one response-level UnexpectedText per contiguous run.
// - Offsets: into the turn (parse_cot_turn, parse_cot), into the whole text (parse_cot_text,
//   parse_plain). Messages are printable ASCII or valid UTF-8 and quote <= 40 input bytes.
// - At most 32 errors are kept per turn/block/response, then one TooManyErrors; at most 4096
//   turns (cot text) or blocks (plain) are parsed, then one response-level TooManyTurns.
//
// Any byte string yields a result: errors are values, never exceptions or crashes.
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "core/pose.hpp"

namespace cadmate {

enum class ResponseMode { Cot, Plain };

// Every error class the parser reports. Names (error_kind_name) are stable: they appear
// in the rewards JSONL `errors` strings.
enum class ParseErrorKind {
    MissingDescription,   // cot: no <description>...</description> where expected
    MissingConstraint,    // cot: no <constraint>...</constraint> where expected
    UnclosedTag,          // an opening tag without its closing tag
    NestedTag,            // a grammar tag inside TEXT (e.g. <description> inside a description)
    NoSelection,          // no "Select <|Part_N|>" found
    BadPartTag,           // "<|Part_" not followed by digits and "|>"
    MissingToAssemble,    // "to assemble ," missing or misspelt after the part tag
    MissingBeginAction,   // no <|begin_of_action|>
    MissingEndAction,     // no <|end_of_action|>
    EmptyTrajectory,      // <|begin_of_action|><|end_of_action|> with no action
    BadAction,            // an action not of the form [n, n, n, n, n, n]
    WrongArity,           // an action with other than six numbers
    BadNumber,            // not a decimal float (includes NaN, inf, hex)
    NumberOutOfRange,     // |x| > 1e4 or overflows a double
    MultipleSelections,   // a second selection that parses, in one cot turn or plain block
    UnexpectedText,       // bytes the grammar does not expect (outside blocks, trailing text)
    InvalidUtf8,          // the text is not valid UTF-8 (reported once; parsing goes on bytewise)
    TooManyErrors,        // more errors than are kept (32): the last entry counts the rest
    TooManyTurns,         // more than 4096 turns (cot text) or blocks (plain): the rest is not parsed
};
const char* error_kind_name(ParseErrorKind k);

struct ParseError {
    ParseErrorKind kind;
    size_t offset = 0;    // byte offset: in the turn (parse_cot_turn/parse_cot), in the whole
                          // text (parse_cot_text, parse_plain)
    std::string message;  // human-readable, names what was expected and what was found
};

struct ParsedTurn {
    // A selection (Select ... <|end_of_action|>) parsed: the turn is executable.
    bool has_selection = false;
    std::string part_id;            // "Part_N" (without <| |>), valid iff has_selection
    std::vector<Action> actions;    // >= 1 action, six finite numbers each, iff has_selection
    // The whole turn (cot) or block (plain) matches the grammar: no errors at all.
    bool well_formed = false;
    std::vector<ParseError> errors;
};

struct ParsedResponse {
    ResponseMode mode = ResponseMode::Plain;
    // cot: one entry per turn, in order; plain: one entry per <trajectory> block, in order.
    std::vector<ParsedTurn> turns;
    // Errors outside any turn/block: plain: stray text between blocks, InvalidUtf8;
    // cot text: text before the first <description>, InvalidUtf8 there. (An unclosed
    // block is an error of that block.)
    std::vector<ParseError> errors;
};

// One cot turn (one assistant message).
ParsedTurn parse_cot_turn(std::string_view text);
// A cot conversation given as its assistant messages.
ParsedResponse parse_cot(const std::vector<std::string>& turns);
// A cot conversation given as one string: turns start at every <description>; text
// before the first one is a response-level UnexpectedText (a selection there is not run).
ParsedResponse parse_cot_text(std::string_view text);
// A plain (Fig. 13) response.
ParsedResponse parse_plain(std::string_view text);

// "Part_3" -> 3, "Part_03" -> 3; -1 when not "Part_" followed by 1 to 9 digits.
long part_number(std::string_view part_id);

}  // namespace cadmate
