// The action-language parser (SPEC 3/4, docs/action-language.md): exact numbers from the
// paper's examples, every error kind, the edge-case decisions, totality on garbage and a
// print/parse round trip. Expected values are literals or come from printf, never from
// the parser's own number reader.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <string>
#include <vector>

#include "parse/action_parser.hpp"
#include "utf8_check.hpp"

namespace cadmate {
namespace {

using cadmate::testing_util::valid_utf8;

using K = ParseErrorKind;

// ---------------------------------------------------------------------------------------
// helpers

const std::string kSel0 =
    "Select <|Part_1|> to assemble, <|begin_of_action|>[0, 0, 0, 0, 0, 0]<|end_of_action|>";

std::string sel(const std::string& part, const std::string& actions) {
    return "Select <|" + part + "|> to assemble, <|begin_of_action|>" + actions + "<|end_of_action|>";
}

std::string cot(const std::string& selection) {
    return "<description>a plate</description>\n<constraint>fits the pin</constraint>\n" + selection;
}

std::string block(const std::string& selection) { return "<trajectory>" + selection + "</trajectory>"; }

const ParseError* find_error(const std::vector<ParseError>& errs, K kind) {
    for (const auto& e : errs)
        if (e.kind == kind) return &e;
    return nullptr;
}

size_t count_errors(const std::vector<ParseError>& errs, K kind) {
    size_t n = 0;
    for (const auto& e : errs) n += e.kind == kind;
    return n;
}

std::string kinds(const std::vector<ParseError>& errs) {
    std::string out;
    for (const auto& e : errs) out += std::string(error_kind_name(e.kind)) + "@" + std::to_string(e.offset) + " ";
    return out;
}


bool printable_message(const std::string& m) {
    if (!valid_utf8(m)) return false;
    for (unsigned char c : m)
        if (c < 0x20 || c == 0x7F) return false;
    return true;
}

void expect_messages_clean(const std::vector<ParseError>& errs, size_t input_size) {
    for (const auto& e : errs) {
        EXPECT_TRUE(printable_message(e.message)) << e.message;
        EXPECT_LE(e.offset, input_size);
        EXPECT_FALSE(e.message.empty());
    }
}

void expect_invariants(const ParsedTurn& t, size_t input_size) {
    EXPECT_EQ(t.well_formed, t.errors.empty());
    if (t.has_selection) {
        EXPECT_FALSE(t.actions.empty());
        EXPECT_TRUE(t.part_id.rfind("Part_", 0) == 0);
    } else {
        EXPECT_TRUE(t.actions.empty());
        EXPECT_FALSE(t.well_formed);
    }
    for (const auto& a : t.actions)
        for (double x : a) EXPECT_TRUE(std::isfinite(x) && std::fabs(x) <= 1e4);
    expect_messages_clean(t.errors, input_size);
}

void expect_invariants(const ParsedResponse& r, size_t input_size) {
    for (const auto& t : r.turns) expect_invariants(t, input_size);
    expect_messages_clean(r.errors, input_size);
}

// One action parsed from a well-formed cot turn holding exactly `actions`.
ParsedTurn turn_with(const std::string& actions) { return parse_cot_turn(cot(sel("Part_1", actions))); }

// ---------------------------------------------------------------------------------------
// The paper's examples

// Fig. 13's few-shot OUTPUT, verbatim (two blank lines and a space line between blocks).
const std::string kFig13 =
    "<trajectory>Select <|Part_3|> to assemble, <|begin_of_action|>[0.7, -1.33, -0.02, 0.00, 0.00, "
    "0.00], [0.00, -5.05, 0.00, 0.00, 0.00, 0.00]<|end_of_action|></trajectory>\n\n"
    "<trajectory>Select <|Part_2|> to assemble, <|begin_of_action|>[1.25, 4.84, -0.16, 0.00, 0.00, "
    "0.00], [0.00, 6.06, 0.00, 0.00, 0.00, 0.00]<|end_of_action|></trajectory>\n\n \n"
    "<trajectory>Select <|Part_0|> to assemble, <|begin_of_action|>[-0.51, -0.46, -1.88, 0.00, 0.00, "
    "0.00], [0.00, 0.00, -7.57, 0.00, 0.00, 0.00]<|end_of_action|></trajectory>\n";

TEST(ActionParser, Fig13ExampleParsesToExactNumbers) {
    const ParsedResponse r = parse_plain(kFig13);
    EXPECT_EQ(r.mode, ResponseMode::Plain);
    EXPECT_TRUE(r.errors.empty()) << kinds(r.errors);
    ASSERT_EQ(r.turns.size(), 3u);
    const std::vector<std::string> ids = {"Part_3", "Part_2", "Part_0"};
    const std::vector<std::vector<Action>> want = {
        {{0.7, -1.33, -0.02, 0.0, 0.0, 0.0}, {0.0, -5.05, 0.0, 0.0, 0.0, 0.0}},
        {{1.25, 4.84, -0.16, 0.0, 0.0, 0.0}, {0.0, 6.06, 0.0, 0.0, 0.0, 0.0}},
        {{-0.51, -0.46, -1.88, 0.0, 0.0, 0.0}, {0.0, 0.0, -7.57, 0.0, 0.0, 0.0}},
    };
    for (size_t i = 0; i < 3; ++i) {
        const ParsedTurn& t = r.turns[i];
        EXPECT_TRUE(t.has_selection);
        EXPECT_TRUE(t.well_formed) << kinds(t.errors);
        EXPECT_EQ(t.part_id, ids[i]);
        ASSERT_EQ(t.actions.size(), 2u);
        for (size_t a = 0; a < 2; ++a)
            for (size_t k = 0; k < 6; ++k) EXPECT_EQ(t.actions[a][k], want[i][a][k]) << i << " " << a << " " << k;
    }
    EXPECT_EQ(part_number(r.turns[0].part_id), 3);
}

// Fig. 14's turns 1, 3 and 7 with the PDF's emphasis marks removed (the real tokens).
const std::string kFig14Turn1 =
    "<description> Part <|Part_5|> is a long, narrow rectangular prism measuring 8.42 units in length, "
    "0.83 units in width, and 0.5 units in height. It features two circular holes, one at each end, "
    "designed for fastening or alignment. The assembled part <|Part_7|> is a long cylindrical rod of "
    "5.81 units in length. </description>\n"
    "<constraint> Part <|Part_5|> can be assembled with Sub-assembly <|Part_7|> because the rectangular "
    "prism's flat surfaces align perfectly with the cylindrical rod. </constraint>\n"
    " Select <|Part_5|> to assemble, <|begin_of_action|>[0.0, 0.0, -3.5, 0.0, 0.0, 0.0]<|end_of_action|>";
const std::string kFig14Turn3 =
    "<description> Part <|Part_4|> is a cylindrical tube with an axial length of 9.09 units and an outer "
    "diameter of approximately 3.3 units (consistent with width and height dimensions of 3.32 and 3.27). "
    "The assembled part <|Part_7|> <|Part_5|> <|Part_3|>) combines a large hollow cylinder. </description>\n"
    "<constraint> Part <|Part_4|> can be assembled with Sub-assembly <|Part_7|> <|Part_5|> <|Part_3|>) "
    "because the cylindrical tube's outer diameter matches. </constraint>\n"
    " Select <|Part_4|> to assemble, <|begin_of_action|>[13.09, 0.0, 0.0, 0.0, 0.0, 0.0]<|end_of_action|>";
const std::string kFig14Turn7 =
    "<description> Part <|Part_2|> is a cylindrical pin with a wider circular base, measuring "
    "approximately 1.0 units in stem length, 1.25 units in base diameter. </description>\n"
    "<constraint> Part <|Part_2|> can be assembled with Sub-assembly <|Part_7|> <|Part_5|> <|Part_3|> "
    "<|Part_4|> <|Part_0|> <|Part_6|> <|Part_11|>) because the cylindrical stem fits. </constraint>\n"
    " Select <|Part_2|> to assemble, <|begin_of_action|>[10.03, 1.21, 4.26, 0.0, 0.0, 0.0]<|end_of_action|>";

void expect_fig14(const ParsedResponse& r) {
    ASSERT_EQ(r.turns.size(), 3u);
    const std::vector<std::string> ids = {"Part_5", "Part_4", "Part_2"};
    const std::vector<Action> want = {{0.0, 0.0, -3.5, 0.0, 0.0, 0.0},
                                      {13.09, 0.0, 0.0, 0.0, 0.0, 0.0},
                                      {10.03, 1.21, 4.26, 0.0, 0.0, 0.0}};
    for (size_t i = 0; i < 3; ++i) {
        const ParsedTurn& t = r.turns[i];
        EXPECT_TRUE(t.has_selection);
        EXPECT_TRUE(t.well_formed) << i << ": " << kinds(t.errors);
        EXPECT_EQ(t.part_id, ids[i]);
        ASSERT_EQ(t.actions.size(), 1u);
        for (size_t k = 0; k < 6; ++k) EXPECT_EQ(t.actions[0][k], want[i][k]);
    }
}

TEST(ActionParser, Fig14CotTurnsParse) {
    const ParsedResponse r = parse_cot({kFig14Turn1, kFig14Turn3, kFig14Turn7});
    EXPECT_EQ(r.mode, ResponseMode::Cot);
    EXPECT_TRUE(r.errors.empty());
    expect_fig14(r);
}

TEST(ActionParser, CotTextSplitsTurnsAtDescriptions) {
    const std::string text = kFig14Turn1 + "\n\n" + kFig14Turn3 + "\n" + kFig14Turn7 + "\n";
    const ParsedResponse r = parse_cot_text(text);
    EXPECT_TRUE(r.errors.empty()) << kinds(r.errors);
    expect_fig14(r);
}

TEST(ActionParser, CotTextOffsetsAreIntoTheWholeText) {
    const std::string t2 = cot(sel("Part_2", "[0, 0, 0, 0, 0]"));  // five numbers
    const std::string text = cot(kSel0) + "\n" + t2;
    const ParsedResponse r = parse_cot_text(text);
    ASSERT_EQ(r.turns.size(), 2u);
    EXPECT_TRUE(r.turns[0].well_formed);
    const ParseError* e = find_error(r.turns[1].errors, K::WrongArity);
    ASSERT_NE(e, nullptr);
    EXPECT_EQ(e->offset, text.rfind('['));
    EXPECT_FALSE(r.turns[1].has_selection);
}

TEST(ActionParser, CotTextBeforeTheFirstDescriptionIsResponseError) {
    const std::string text = "Sure! Here is the plan.\n" + cot(kSel0);
    const ParsedResponse r = parse_cot_text(text);
    ASSERT_EQ(r.turns.size(), 1u);
    EXPECT_TRUE(r.turns[0].well_formed);
    ASSERT_EQ(r.errors.size(), 1u);
    EXPECT_EQ(r.errors[0].kind, K::UnexpectedText);
    EXPECT_EQ(r.errors[0].offset, 0u);
    // Only whitespace before it is fine, and no <description> at all gives no turn.
    EXPECT_TRUE(parse_cot_text(" \n\t" + cot(kSel0)).errors.empty());
    const ParsedResponse none = parse_cot_text(kSel0);
    EXPECT_TRUE(none.turns.empty());
    EXPECT_EQ(count_errors(none.errors, K::UnexpectedText), 1u);
}

// ---------------------------------------------------------------------------------------
// whitespace, numbers, arity

std::string join(const std::vector<std::string>& tokens, const std::string& sep) {
    std::string out;
    for (size_t i = 0; i < tokens.size(); ++i) out += (i ? sep : "") + tokens[i];
    return out;
}

const std::vector<std::string> kSelTokens = {
    "Select", "<|Part_3|>", "to", "assemble", ",", "<|begin_of_action|>", "[", "0.7", ",", "-1.33", ",",
    "-0.02", ",", "0", ",", "0", ",", "0.5", "]", ",", "[", "0", ",", "-5.05", ",", "0", ",", "0", ",",
    "0", ",", "1e-3", "]", "<|end_of_action|>"};

void expect_same(const ParsedTurn& a, const ParsedTurn& b) {
    EXPECT_EQ(a.has_selection, b.has_selection);
    EXPECT_EQ(a.well_formed, b.well_formed);
    EXPECT_EQ(a.part_id, b.part_id);
    EXPECT_EQ(a.actions, b.actions);
    EXPECT_EQ(a.errors.size(), b.errors.size());
}

TEST(ActionParser, WhitespaceVariantsParseIdentically) {
    std::vector<std::string> plain = {"<trajectory>"};
    plain.insert(plain.end(), kSelTokens.begin(), kSelTokens.end());
    plain.push_back("</trajectory>");
    std::vector<std::string> turn = {"<description>", "d", "</description>", "<constraint>", "c",
                                     "</constraint>"};
    turn.insert(turn.end(), kSelTokens.begin(), kSelTokens.end());

    const ParsedResponse ref = parse_plain(join(plain, " "));
    ASSERT_EQ(ref.turns.size(), 1u);
    ASSERT_TRUE(ref.turns[0].well_formed) << kinds(ref.turns[0].errors);
    const Action want0 = {0.7, -1.33, -0.02, 0.0, 0.0, 0.5};
    EXPECT_EQ(ref.turns[0].actions[0], want0);
    EXPECT_EQ(ref.turns[0].actions[1][5], 0.001);

    for (const std::string sep : {"", "\n", "\t", " \r\n\t\v\f ", "\n\n\n    "}) {
        const ParsedResponse p = parse_plain("\n" + join(plain, sep) + sep + "\n");
        ASSERT_EQ(p.turns.size(), 1u);
        EXPECT_TRUE(p.errors.empty());
        expect_same(p.turns[0], ref.turns[0]);
        const ParsedTurn c = parse_cot_turn(sep + join(turn, sep) + sep);
        EXPECT_TRUE(c.well_formed) << kinds(c.errors);
        expect_same(c, ref.turns[0]);
    }
}

TEST(ActionParser, ExponentAndShortForms) {
    const ParsedTurn t = turn_with("[1e-3, -2.5E+2, .5, 5., +3, 0001.50], [-0, 1e-400, 2E1, -.25e-1, 7e0, 0.]");
    ASSERT_TRUE(t.well_formed) << kinds(t.errors);
    const Action a0 = {0.001, -250.0, 0.5, 5.0, 3.0, 1.5};
    const Action a1 = {0.0, 0.0, 20.0, -0.025, 7.0, 0.0};
    EXPECT_EQ(t.actions[0], a0);
    EXPECT_EQ(t.actions[1], a1);
    EXPECT_TRUE(std::signbit(t.actions[1][0]));   // "-0" keeps its sign
    EXPECT_FALSE(std::signbit(t.actions[1][1]));  // underflow reads as +0
}

TEST(ActionParser, MagnitudeLimit) {
    EXPECT_TRUE(turn_with("[1e4, -1e4, 10000, -10000.0, 1E+4, 0]").well_formed);
    EXPECT_EQ(turn_with("[1e4, 0, 0, 0, 0, 0]").actions[0][0], 10000.0);
    for (const std::string bad : {"10000.0001", "-10000.0001", "1e308", "-1e308", "1e999", "1e4000",
                                  "1e99999999999999999999", "1.e5"}) {
        const ParsedTurn t = turn_with("[0, " + bad + ", 0, 0, 0, 0]");
        EXPECT_FALSE(t.has_selection) << bad;
        const ParseError* e = find_error(t.errors, K::NumberOutOfRange);
        ASSERT_NE(e, nullptr) << bad << ": " << kinds(t.errors);
        EXPECT_NE(e->message.find(bad.substr(0, 12)), std::string::npos) << e->message;
        EXPECT_NE(e->message.find("number 2"), std::string::npos) << e->message;
    }
}

TEST(ActionParser, NonDecimalNumbersAreBadNumber) {
    for (const std::string bad : {"nan", "NaN", "-nan", "inf", "-inf", "+inf", "infinity", "0x10", "0x1p3", "-",
                                  "+", ".", "+.e5", "-.e1", "1e", "1e+", "1.2.3", "--1", "+-1", "1f", "1_000",
                                  "\xe2\x88\x92" "1", "1..2", "e5", "1e5.0"}) {
        const ParsedTurn t = turn_with("[0, 0, " + bad + ", 0, 0, 0]");
        EXPECT_FALSE(t.has_selection) << bad;
        const ParseError* e = find_error(t.errors, K::BadNumber);
        ASSERT_NE(e, nullptr) << bad << ": " << kinds(t.errors);
        const std::string text = cot(sel("Part_1", "[0, 0, " + bad + ", 0, 0, 0]"));
        EXPECT_EQ(e->offset, text.find("[0, 0, ") + 7) << bad;
        EXPECT_TRUE(printable_message(e->message));
    }
}

TEST(ActionParser, WrongArity) {
    for (const auto& [actions, n] : std::vector<std::pair<std::string, size_t>>{
             {"[1, 2, 3, 4, 5]", 5}, {"[1, 2, 3, 4, 5, 6, 7]", 7}, {"[]", 0}, {"[ 1 ]", 1}}) {
        const std::string text = cot(sel("Part_1", "[0, 0, 0, 0, 0, 0], [0, 0, 0, 0, 0, 0], " + actions));
        const ParsedTurn t = parse_cot_turn(text);
        EXPECT_FALSE(t.has_selection) << actions;
        EXPECT_TRUE(t.actions.empty());
        const ParseError* e = find_error(t.errors, K::WrongArity);
        ASSERT_NE(e, nullptr) << actions << ": " << kinds(t.errors);
        EXPECT_EQ(e->offset, text.rfind('[')) << actions;
        EXPECT_NE(e->message.find("action 3 has " + std::to_string(n) + " numbers, expected 6"), std::string::npos)
            << e->message;
    }
}

// ---------------------------------------------------------------------------------------
// every error kind, by kind and offset

struct KindCase {
    const char* name;
    char mode;  // 't' cot turn, 'p' plain, 'x' cot text
    std::string input;
    K kind;
    std::string anchor;  // the error's offset is input.find(anchor) (rfind if anchor starts with '~')
    bool response_level = false;
};

std::vector<KindCase> kind_cases() {
    const std::string desc = "<description>d</description>";
    const std::string cons = "<constraint>c</constraint>";
    return {
        {"missing_description", 't', cons + kSel0, K::MissingDescription, "<constraint>"},
        {"missing_description_end", 't', "  ", K::MissingDescription, "@end"},
        {"missing_constraint", 't', desc + " " + kSel0, K::MissingConstraint, "Select"},
        {"missing_constraint_end", 't', desc + "\n", K::MissingConstraint, "\n"},
        {"unclosed_description", 't', "<description>d " + cons + kSel0, K::UnclosedTag, "<description>"},
        {"unclosed_trajectory", 'p', "<trajectory>" + kSel0, K::UnclosedTag, "<trajectory>"},
        {"nested_description", 't', "<description>a <description> b</description>" + cons + kSel0, K::NestedTag,
         "~<description>"},
        {"nested_trajectory", 'p', "<trajectory><trajectory>" + kSel0 + "</trajectory>", K::NestedTag,
         "~<trajectory>"},
        {"no_selection", 't', desc + cons, K::NoSelection, "@end"},
        {"no_selection_block", 'p', "<trajectory> </trajectory>", K::NoSelection, "<trajectory>"},
        {"bad_part_tag_letters", 't', desc + cons + sel("Part_x", "[0,0,0,0,0,0]"), K::BadPartTag, "<|Part_"},
        {"bad_part_tag_no_tag", 't', desc + cons + "Select Part_3 to assemble", K::BadPartTag, "Part_3"},
        {"bad_part_tag_ten_digits", 't', desc + cons + sel("Part_1234567890", "[0,0,0,0,0,0]"), K::BadPartTag,
         "<|Part_"},
        {"bad_part_tag_sign", 't', desc + cons + sel("Part_-1", "[0,0,0,0,0,0]"), K::BadPartTag, "<|Part_"},
        {"bad_part_tag_unclosed", 't', desc + cons + "Select <|Part_3 |> to assemble", K::BadPartTag, "<|Part_"},
        {"missing_to_assemble", 't',
         desc + cons + "Select <|Part_1|> to asemble, <|begin_of_action|>[0,0,0,0,0,0]<|end_of_action|>",
         K::MissingToAssemble, "to asemble"},
        {"missing_begin_action", 't', desc + cons + "Select <|Part_1|> to assemble, [0,0,0,0,0,0]<|end_of_action|>",
         K::MissingBeginAction, "[0,"},
        {"missing_begin_action_text", 't', desc + cons + "Select <|Part_1|> to assemble, go", K::MissingBeginAction,
         "go"},
        {"missing_end_action_eof", 't',
         desc + cons + "Select <|Part_1|> to assemble, <|begin_of_action|>[0,0,0,0,0,0]", K::MissingEndAction,
         "@end"},
        {"missing_end_action_close", 'p',
         "<trajectory>Select <|Part_1|> to assemble, <|begin_of_action|>[0,0,0,0,0,0] </trajectory>",
         K::MissingEndAction, "</trajectory>"},
        {"empty_trajectory", 't', desc + cons + sel("Part_1", " "), K::EmptyTrajectory, "<|begin_of_action|>"},
        {"bad_action_no_comma", 't', desc + cons + sel("Part_1", "[0,0,0,0,0,0] [1,1,1,1,1,1]"), K::BadAction,
         "[1,"},
        {"bad_action_spaces", 't', desc + cons + sel("Part_1", "[0 1 2 3 4 5]"), K::BadAction, "1 2"},
        {"bad_action_trailing_comma", 't', desc + cons + sel("Part_1", "[0,0,0,0,0,0],"), K::BadAction,
         "<|end_of_action|>"},
        {"bad_action_trailing_comma_in_action", 't', desc + cons + sel("Part_1", "[0,0,0,0,0,0,]"), K::BadAction,
         "]"},
        {"bad_action_no_bracket", 't', desc + cons + sel("Part_1", "0,0,0,0,0,0"), K::BadAction, "0,0"},
        {"bad_action_parens", 't', desc + cons + sel("Part_1", "(0,0,0,0,0,0)"), K::BadAction, "(0"},
        {"wrong_arity", 't', desc + cons + sel("Part_1", "[0,0,0,0,0]"), K::WrongArity, "[0,"},
        {"bad_number", 't', desc + cons + sel("Part_1", "[0,0,inf,0,0,0]"), K::BadNumber, "inf"},
        {"number_out_of_range", 't', desc + cons + sel("Part_1", "[0,0,0,0,0,1e308]"), K::NumberOutOfRange,
         "1e308"},
        {"multiple_selections", 't', desc + cons + kSel0 + " " + kSel0, K::MultipleSelections, "~Select"},
        {"multiple_selections_block", 'p', block(kSel0 + kSel0), K::MultipleSelections, "~Select"},
        {"unexpected_text_trailing", 't', desc + cons + kSel0 + " Done.", K::UnexpectedText, "Done."},
        {"unexpected_text_between_blocks", 'p', block(kSel0) + " and " + block(kSel0), K::UnexpectedText, "and",
         true},
        {"unexpected_text_in_block", 'p', block("Here: " + kSel0), K::UnexpectedText, "Here"},
        {"unexpected_text_cot_preamble", 'x', "ok " + desc + cons + kSel0, K::UnexpectedText, "ok", true},
        {"invalid_utf8", 't', "<description>caf\xc3\x28</description>" + cons + kSel0, K::InvalidUtf8, "\xc3"},
        {"invalid_utf8_plain", 'p', block(kSel0) + "\xff", K::InvalidUtf8, "\xff", true},
        {"too_many_errors", 't', desc + cons + kSel0 + [] {
             std::string s;
             for (int i = 0; i < 40; ++i) s += " Select x";  // 40 failed attempts
             return s;
         }(),
         K::TooManyErrors, "@any"},
        {"too_many_turns", 'p', [] {
             std::string s;
             for (int i = 0; i < 4100; ++i) s += block(kSel0);
             return s;
         }(),
         K::TooManyTurns, "@4096", true},
        {"too_many_turns_cot", 'x', [] {
             std::string s;
             for (int i = 0; i < 4097; ++i) s += cot(kSel0);
             return s;
         }(),
         K::TooManyTurns, "@4096", true},
    };
}

TEST(ActionParser, EveryErrorKindIsProduced) {
    std::vector<bool> seen(static_cast<size_t>(K::TooManyTurns) + 1, false);
    for (const KindCase& c : kind_cases()) {
        SCOPED_TRACE(c.name);
        std::vector<ParseError> errs;
        size_t turns = 0;
        if (c.mode == 't') {
            const ParsedTurn t = parse_cot_turn(c.input);
            expect_invariants(t, c.input.size());
            errs = t.errors;
            turns = 1;
        } else {
            const ParsedResponse r = c.mode == 'p' ? parse_plain(c.input) : parse_cot_text(c.input);
            expect_invariants(r, c.input.size());
            turns = r.turns.size();
            if (c.response_level) errs = r.errors;
            else if (!r.turns.empty()) errs = r.turns[0].errors;
        }
        (void)turns;
        const ParseError* e = find_error(errs, c.kind);
        ASSERT_NE(e, nullptr) << "got: " << kinds(errs);
        seen[static_cast<size_t>(c.kind)] = true;
        size_t want;
        if (c.anchor == "@any") continue;
        if (c.anchor == "@end") want = c.input.size();
        else if (c.anchor == "@4096") want = c.input.size() / (c.mode == 'p' ? 4100 : 4097) * 4096;
        else if (c.anchor[0] == '~') want = c.input.rfind(c.anchor.substr(1));
        else want = c.input.find(c.anchor);
        ASSERT_NE(want, std::string::npos);
        EXPECT_EQ(e->offset, want) << e->message;
    }
    for (size_t k = 0; k < seen.size(); ++k)
        EXPECT_TRUE(seen[k]) << error_kind_name(static_cast<K>(k)) << " is never produced";
}

TEST(ActionParser, ErrorKindNamesAreDistinctSnakeCase) {
    std::vector<std::string> names;
    for (size_t k = 0; k <= static_cast<size_t>(K::TooManyTurns); ++k) {
        const std::string n = error_kind_name(static_cast<K>(k));
        for (char c : n) EXPECT_TRUE((c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_') << n;
        for (const auto& m : names) EXPECT_NE(n, m);
        names.push_back(n);
    }
    EXPECT_STREQ(error_kind_name(K::BadNumber), "bad_number");
}

TEST(ActionParser, TurnsBeyondTheLimitAreNotParsed) {
    std::string text;
    for (int i = 0; i < 5000; ++i) text += block(sel("Part_" + std::to_string(i), "[0,0,0,0,0,1]"));
    const ParsedResponse r = parse_plain(text);
    ASSERT_EQ(r.turns.size(), 4096u);
    EXPECT_TRUE(r.turns.back().well_formed);
    EXPECT_EQ(r.turns.back().part_id, "Part_4095");
    ASSERT_EQ(r.errors.size(), 1u);
    EXPECT_EQ(r.errors[0].kind, K::TooManyTurns);
    EXPECT_EQ(r.errors[0].offset, text.find("<trajectory>Select <|Part_4096|>"));
    // The cut is reported even when the response's error list is already full.
    std::string noisy;
    for (int i = 0; i < 4100; ++i) noisy += "x" + block(kSel0);
    const ParsedResponse n = parse_plain(noisy);
    EXPECT_EQ(n.turns.size(), 4096u);
    EXPECT_EQ(count_errors(n.errors, K::TooManyTurns), 1u);
    EXPECT_EQ(count_errors(n.errors, K::TooManyErrors), 1u);
    EXPECT_EQ(n.errors.size(), 34u);
}

TEST(ActionParser, TooManyErrorsCountsTheRest) {
    std::string text = cot(kSel0);
    for (int i = 0; i < 40; ++i) text += " Select x";
    const ParsedTurn t = parse_cot_turn(text);
    EXPECT_TRUE(t.has_selection);
    ASSERT_EQ(t.errors.size(), 33u);
    EXPECT_EQ(count_errors(t.errors, K::BadPartTag), 32u);
    EXPECT_EQ(t.errors.back().kind, K::TooManyErrors);
    EXPECT_NE(t.errors.back().message.find("8 more errors"), std::string::npos) << t.errors.back().message;
}

// ---------------------------------------------------------------------------------------
// SPEC 4 semantics and the edge-case decisions

TEST(ActionParser, SelectionExecutedWithoutDescription) {
    const std::string text = "<constraint>c</constraint>\n" + sel("Part_4", "[1, 2, 3, 0, 0, 0.5]");
    const ParsedTurn t = parse_cot_turn(text);
    EXPECT_TRUE(t.has_selection);
    EXPECT_FALSE(t.well_formed);
    EXPECT_EQ(t.part_id, "Part_4");
    const Action want = {1, 2, 3, 0, 0, 0.5};
    ASSERT_EQ(t.actions.size(), 1u);
    EXPECT_EQ(t.actions[0], want);
    ASSERT_EQ(t.errors.size(), 1u);
    EXPECT_EQ(t.errors[0].kind, K::MissingDescription);
    // Nothing but the selection: both missing elements are reported, still executed.
    const ParsedTurn bare = parse_cot_turn(kSel0);
    EXPECT_TRUE(bare.has_selection);
    EXPECT_EQ(count_errors(bare.errors, K::MissingDescription), 1u);
    EXPECT_EQ(count_errors(bare.errors, K::MissingConstraint), 1u);
    EXPECT_EQ(bare.errors.size(), 2u);
}

TEST(ActionParser, TurnsWithoutParsableSelectionMoveNothing) {
    for (const std::string actions : {"[0, 0, x, 0, 0, 0]", "[0, 0, 0, 0, 0]"}) {
        const ParsedTurn t = parse_cot_turn(cot(sel("Part_1", actions)));
        EXPECT_FALSE(t.has_selection);
        EXPECT_TRUE(t.part_id.empty());
        EXPECT_TRUE(t.actions.empty());
        EXPECT_EQ(t.errors.size(), 1u) << kinds(t.errors);  // the cause, not a cascade
    }
    const ParsedTurn no_end =
        parse_cot_turn(cot("Select <|Part_1|> to assemble, <|begin_of_action|>[0, 0, 0, 0, 0, 0]"));
    EXPECT_FALSE(no_end.has_selection);
    EXPECT_EQ(count_errors(no_end.errors, K::MissingEndAction), 1u);
}

TEST(ActionParser, TextBetweenConstraintAndSelect) {
    const std::string text = "<description>d</description><constraint>c</constraint> So: " + kSel0;
    const ParsedTurn t = parse_cot_turn(text);
    EXPECT_TRUE(t.has_selection);
    EXPECT_FALSE(t.well_formed);
    ASSERT_EQ(t.errors.size(), 1u);
    EXPECT_EQ(t.errors[0].kind, K::UnexpectedText);
    EXPECT_EQ(t.errors[0].offset, text.find("So:"));
    EXPECT_NE(t.errors[0].message.find("expected 'Select"), std::string::npos) << t.errors[0].message;
}

TEST(ActionParser, OnlyTheFirstSelectionIsExecuted) {
    const std::string text = cot(sel("Part_2", "[1, 0, 0, 0, 0, 0]")) + "\n" + sel("Part_3", "[2, 0, 0, 0, 0, 0]");
    const ParsedTurn t = parse_cot_turn(text);
    EXPECT_TRUE(t.has_selection);
    EXPECT_EQ(t.part_id, "Part_2");
    EXPECT_EQ(t.actions[0][0], 1.0);
    ASSERT_EQ(t.errors.size(), 1u);
    EXPECT_EQ(t.errors[0].kind, K::MultipleSelections);
    EXPECT_EQ(t.errors[0].offset, text.rfind("Select"));
    // A failed attempt first: the next one that parses is executed (no MultipleSelections).
    const std::string retry = cot(sel("Part_2", "[1, 0, 0, 0, 0]")) + "\n" + sel("Part_3", "[2, 0, 0, 0, 0, 0]");
    const ParsedTurn r = parse_cot_turn(retry);
    EXPECT_TRUE(r.has_selection);
    EXPECT_EQ(r.part_id, "Part_3");
    EXPECT_EQ(count_errors(r.errors, K::WrongArity), 1u);
    EXPECT_EQ(count_errors(r.errors, K::MultipleSelections), 0u);
}

TEST(ActionParser, ToAssembleShortFormOfFig11IsToleratedButReported) {
    for (const std::string head : {"Select <|Part_6|>, ", "Select <|Part_6|> ", "Select <|Part_6|> to assemble "}) {
        const ParsedTurn t = parse_cot_turn(cot(head + "<|begin_of_action|>[0, 0, 1, 0, 0, 0]<|end_of_action|>"));
        EXPECT_TRUE(t.has_selection) << head;
        EXPECT_EQ(t.part_id, "Part_6");
        ASSERT_EQ(t.errors.size(), 1u) << head << kinds(t.errors);
        EXPECT_EQ(t.errors[0].kind, K::MissingToAssemble);
    }
    for (const std::string head : {"Select <|Part_6|> to asemble, ", "Select <|Part_6|> now, ",
                                   "Select <|Part_6|> To Assemble, "}) {
        const ParsedTurn t = parse_cot_turn(cot(head + "<|begin_of_action|>[0, 0, 1, 0, 0, 0]<|end_of_action|>"));
        EXPECT_FALSE(t.has_selection) << head;
        EXPECT_EQ(count_errors(t.errors, K::MissingToAssemble), 1u) << head;
    }
}

TEST(ActionParser, CaseSensitivity) {
    const ParsedTurn lower = parse_cot_turn(
        "<description>d</description><constraint>c</constraint>select <|Part_1|> to assemble, "
        "<|begin_of_action|>[0,0,0,0,0,0]<|end_of_action|>");
    EXPECT_FALSE(lower.has_selection);
    EXPECT_EQ(count_errors(lower.errors, K::NoSelection), 1u);
    const ParsedTurn upper_tag = parse_cot_turn("<Description>d</Description><constraint>c</constraint>" + kSel0);
    EXPECT_TRUE(upper_tag.has_selection);
    EXPECT_EQ(count_errors(upper_tag.errors, K::UnexpectedText), 1u);
    EXPECT_EQ(count_errors(upper_tag.errors, K::MissingDescription), 1u);
    const ParsedTurn part = parse_cot_turn(cot(sel("part_1", "[0,0,0,0,0,0]")));
    EXPECT_FALSE(part.has_selection);
    EXPECT_EQ(count_errors(part.errors, K::BadPartTag), 1u);
    // "Selected" is a word of its own, not the keyword.
    const ParsedTurn word = parse_cot_turn(cot("Selected <|Part_1|>"));
    EXPECT_EQ(count_errors(word.errors, K::NoSelection), 1u);
}

TEST(ActionParser, PartNumbers) {
    const ParsedTurn z = parse_cot_turn(cot(sel("Part_007", "[0,0,0,0,0,0]")));
    EXPECT_TRUE(z.well_formed);
    EXPECT_EQ(z.part_id, "Part_007");  // literal: ids are compared as strings
    const ParsedTurn nine = parse_cot_turn(cot(sel("Part_999999999", "[0,0,0,0,0,0]")));
    EXPECT_TRUE(nine.well_formed);
    EXPECT_EQ(part_number(nine.part_id), 999999999);
    EXPECT_EQ(part_number("Part_3"), 3);
    EXPECT_EQ(part_number("Part_0"), 0);
    EXPECT_EQ(part_number("Part_007"), 7);
    EXPECT_EQ(part_number("Part_11"), 11);
    for (const char* bad : {"Part_", "Part_x", "Part_-3", "Part_+3", "part_3", "Part_3a", "Part_1234567890", "",
                            "Part3", "<|Part_3|>", " Part_3"})
        EXPECT_EQ(part_number(bad), -1) << bad;
}

TEST(ActionParser, UnclosedConstraintStillExecutesItsSelection) {
    const std::string text = "<description>d</description>\n<constraint>c\n" + sel("Part_9", "[0,0,2,0,0,0]");
    const ParsedTurn t = parse_cot_turn(text);
    EXPECT_TRUE(t.has_selection);
    EXPECT_EQ(t.part_id, "Part_9");
    EXPECT_EQ(t.actions[0][2], 2.0);
    ASSERT_EQ(t.errors.size(), 1u) << kinds(t.errors);  // the begin/end tags are not NestedTag
    EXPECT_EQ(t.errors[0].kind, K::UnclosedTag);
    EXPECT_EQ(t.errors[0].offset, text.find("<constraint>"));
    // An unclosed description ends at <constraint>; the turn goes on normally.
    const ParsedTurn d = parse_cot_turn("<description>d <constraint>c</constraint>" + kSel0);
    EXPECT_TRUE(d.has_selection);
    EXPECT_EQ(d.errors.size(), 1u) << kinds(d.errors);
}

TEST(ActionParser, GrammarTagsInsideTextAreNested) {
    const std::string text = "<description>uses </trajectory> and <|end_of_action|></description>"
                             "<constraint>c <constraint></constraint>" + kSel0;
    const ParsedTurn t = parse_cot_turn(text);
    EXPECT_TRUE(t.has_selection);
    EXPECT_EQ(count_errors(t.errors, K::NestedTag), 3u) << kinds(t.errors);
    EXPECT_EQ(t.errors.size(), 3u);
    // Part tags and the word Select are ordinary text in a description.
    const ParsedTurn ok = parse_cot_turn("<description>Select <|Part_2|> first</description><constraint>"
                                         "<|Part_3|> then</constraint>" + kSel0);
    EXPECT_TRUE(ok.well_formed) << kinds(ok.errors);
}

TEST(ActionParser, OutOfOrderElements) {
    const ParsedTurn t = parse_cot_turn(kSel0 + "<description>d</description><constraint>c</constraint>");
    EXPECT_TRUE(t.has_selection);
    EXPECT_EQ(count_errors(t.errors, K::MissingDescription), 1u);
    EXPECT_EQ(count_errors(t.errors, K::MissingConstraint), 1u);
    EXPECT_EQ(count_errors(t.errors, K::UnexpectedText), 1u) << kinds(t.errors);  // one run after it
    const ParsedTurn twice = parse_cot_turn("<description>d</description><description>e</description>"
                                            "<constraint>c</constraint>" + kSel0);
    EXPECT_TRUE(twice.has_selection);
    EXPECT_EQ(count_errors(twice.errors, K::UnexpectedText), 1u) << kinds(twice.errors);
}

TEST(ActionParser, PlainBlocksWithStrayTextBetween) {
    const std::string a = block(sel("Part_1", "[1,0,0,0,0,0]"));
    const std::string b = block(sel("Part_2", "[0,2,0,0,0,0]"));
    const std::string text = "  " + a + "\nHere comes the next part:\n" + b + "\n";
    const ParsedResponse r = parse_plain(text);
    ASSERT_EQ(r.turns.size(), 2u);
    EXPECT_TRUE(r.turns[0].well_formed);
    EXPECT_TRUE(r.turns[1].well_formed);
    EXPECT_EQ(r.turns[1].actions[0][1], 2.0);
    ASSERT_EQ(r.errors.size(), 1u);  // one per contiguous run, not per byte or word
    EXPECT_EQ(r.errors[0].kind, K::UnexpectedText);
    EXPECT_EQ(r.errors[0].offset, text.find("Here"));
    // Two separate runs are two errors; a stray close tag is stray text.
    const ParsedResponse two = parse_plain("x" + a + "</trajectory> y" + b + "z");
    EXPECT_EQ(two.turns.size(), 2u);
    EXPECT_EQ(count_errors(two.errors, K::UnexpectedText), 3u) << kinds(two.errors);
    // A selection outside any block is not executed.
    const ParsedResponse bare = parse_plain(kSel0);
    EXPECT_TRUE(bare.turns.empty());
    EXPECT_EQ(bare.errors.size(), 1u);
}

TEST(ActionParser, PlainBadBlocksAreNotExecutedOthersAre) {
    const std::string text = block(sel("Part_1", "[1,0,0,0,0]")) + "\n" + block(sel("Part_2", "[0,2,0,0,0,0]")) +
                             "\n" + block(sel("Part_3", "[0,0,nan,0,0,0]"));
    const ParsedResponse r = parse_plain(text);
    ASSERT_EQ(r.turns.size(), 3u);
    EXPECT_FALSE(r.turns[0].has_selection);
    EXPECT_TRUE(r.turns[1].well_formed);
    EXPECT_FALSE(r.turns[2].has_selection);
    EXPECT_TRUE(r.errors.empty()) << kinds(r.errors);
    EXPECT_EQ(r.turns[0].errors.size(), 1u) << kinds(r.turns[0].errors);
    EXPECT_EQ(r.turns[2].errors.size(), 1u) << kinds(r.turns[2].errors);
}

TEST(ActionParser, NestedTrajectory) {
    const std::string text = "<trajectory><trajectory>" + kSel0 + "</trajectory></trajectory>";
    const ParsedResponse r = parse_plain(text);
    ASSERT_EQ(r.turns.size(), 1u);
    EXPECT_TRUE(r.turns[0].has_selection);  // the selection inside is found and executed
    EXPECT_FALSE(r.turns[0].well_formed);
    ASSERT_EQ(r.turns[0].errors.size(), 1u);
    EXPECT_EQ(r.turns[0].errors[0].kind, K::NestedTag);
    EXPECT_EQ(r.turns[0].errors[0].offset, 12u);
    ASSERT_EQ(r.errors.size(), 1u);  // the outer close is stray
    EXPECT_EQ(r.errors[0].offset, text.rfind("</trajectory>"));
    // After a selection, <trajectory> starts the next block and the open one is unclosed.
    const ParsedResponse next = parse_plain("<trajectory>" + kSel0 + "<trajectory>" + kSel0 + "</trajectory>");
    ASSERT_EQ(next.turns.size(), 2u);
    EXPECT_TRUE(next.turns[0].has_selection);
    EXPECT_EQ(next.turns[0].errors.size(), 1u);
    EXPECT_EQ(next.turns[0].errors[0].kind, K::UnclosedTag);
    EXPECT_TRUE(next.turns[1].well_formed);
}

TEST(ActionParser, InvalidUtf8ReportedOnce) {
    const std::string text = "<description>\xff\xfe bad \xc0\xaf and \xed\xa0\x80</description>"
                             "<constraint>\xe2\x82</constraint>" + kSel0;
    const ParsedTurn t = parse_cot_turn(text);
    EXPECT_TRUE(t.has_selection);
    ASSERT_EQ(t.errors.size(), 1u) << kinds(t.errors);
    EXPECT_EQ(t.errors[0].kind, K::InvalidUtf8);
    EXPECT_EQ(t.errors[0].offset, 13u);
    EXPECT_TRUE(printable_message(t.errors[0].message)) << t.errors[0].message;
    // Valid multi-byte text (CJK, Greek, emoji) is fine.
    EXPECT_TRUE(parse_cot_turn("<description>零件 Δx 🔩</description><constraint>c</constraint>" + kSel0).well_formed);
    // NUL bytes are ordinary bytes.
    const std::string nul = std::string("<description>a") + '\0' + "b</description><constraint>c</constraint>" + kSel0;
    EXPECT_TRUE(parse_cot_turn(nul).well_formed);
    const ParsedTurn nul_num = turn_with(std::string("[0,0,\0,0,0,0]", 13));
    EXPECT_EQ(count_errors(nul_num.errors, K::BadNumber), 1u);
}

TEST(ActionParser, MessagesAreEscapedAndShort) {
    std::string junk = "\x01\x02\xff\x80\n\t'\\";
    for (int i = 0; i < 100; ++i) junk += "\xc3";
    const ParsedResponse r = parse_plain(junk);
    ASSERT_FALSE(r.errors.empty());
    for (const auto& e : r.errors) {
        EXPECT_TRUE(printable_message(e.message)) << e.message;
        EXPECT_LT(e.message.size(), 300u);
    }
    const ParseError* u = find_error(r.errors, K::UnexpectedText);
    ASSERT_NE(u, nullptr);
    EXPECT_NE(u->message.find("'\\x01\\x02\\xFF\\x80\\n\\t\\'\\\\"), std::string::npos) << u->message;
    // A character cut by the 40-byte window is left out rather than split.
    std::string greek = "x";
    for (int i = 0; i < 30; ++i) greek += "\xce\x94";
    const ParsedResponse g = parse_plain(greek);
    ASSERT_EQ(g.errors.size(), 1u);
    EXPECT_TRUE(valid_utf8(g.errors[0].message));
    EXPECT_NE(g.errors[0].message.find("'..."), std::string::npos) << g.errors[0].message;
}

// ---------------------------------------------------------------------------------------
// totality on large garbage (no timing: it has to return, with errors)

std::string random_bytes(size_t n, uint32_t seed) {
    std::mt19937 rng(seed);
    std::string s(n, '\0');
    for (auto& c : s) c = static_cast<char>(rng() & 0xFF);
    return s;
}

std::string repeat(const std::string& unit, size_t bytes) {
    std::string s;
    s.reserve(bytes + unit.size());
    while (s.size() < bytes) s += unit;
    return s;
}

constexpr size_t k10MB = 10u << 20;

TEST(ActionParserGarbage, TenMegabytesOfRandomBytes) {
    const std::string s = random_bytes(k10MB, 12345);
    const ParsedResponse p = parse_plain(s);
    EXPECT_FALSE(p.errors.empty());
    expect_invariants(p, s.size());
    const ParsedTurn t = parse_cot_turn(s);
    EXPECT_FALSE(t.errors.empty());
    EXPECT_FALSE(t.has_selection);
    expect_invariants(t, s.size());
    const ParsedResponse x = parse_cot_text(s);
    EXPECT_FALSE(x.errors.empty());
    expect_invariants(x, s.size());
}

TEST(ActionParserGarbage, TenMegabytesOfRepeatedPrefixes) {
    for (const std::string unit : {"<trajectory>Select <|Part_", "Select <|Part_1|> to assemble, <|begin_of_action|>[",
                                   "<description>", "<|begin_of_action|>", "[0,0,0,0,0,0],", "Select ", "<",
                                   "<trajectory>", "<description>Select <|Part_1|>"}) {
        SCOPED_TRACE(unit);
        const std::string s = repeat(unit, k10MB);
        const ParsedResponse p = parse_plain(s);
        EXPECT_TRUE(!p.errors.empty() || !p.turns.empty());
        for (const auto& t : p.turns) EXPECT_FALSE(t.well_formed);
        const ParsedTurn t = parse_cot_turn(s);
        EXPECT_FALSE(t.errors.empty());
        EXPECT_LE(t.errors.size(), 33u);
        const ParsedResponse x = parse_cot_text(s);
        EXPECT_TRUE(!x.errors.empty() || !x.turns.empty());
        for (const auto& tt : x.turns) EXPECT_FALSE(tt.well_formed);
    }
}

TEST(ActionParserGarbage, HugeDigitRuns) {
    const std::string digits(k10MB, '7');
    const ParsedTurn big = turn_with("[" + digits + ",0,0,0,0,0]");
    EXPECT_EQ(count_errors(big.errors, K::NumberOutOfRange), 1u) << kinds(big.errors);
    // Ten million leading zeros are still the number 1.
    const ParsedTurn one = turn_with("[" + std::string(k10MB, '0') + "1,0,0,0,0,0]");
    EXPECT_TRUE(one.well_formed) << kinds(one.errors);
    EXPECT_EQ(one.actions[0][0], 1.0);
    const ParsedTurn tiny = turn_with("[0." + std::string(k10MB, '0') + "1,0,0,0,0,0]");
    EXPECT_TRUE(tiny.well_formed);
    EXPECT_EQ(tiny.actions[0][0], 0.0);
    const ParsedTurn exp = turn_with("[1e" + digits + ",0,0,0,0,0]");
    EXPECT_EQ(count_errors(exp.errors, K::NumberOutOfRange), 1u);
    const ParsedTurn part = parse_cot_turn(cot("Select <|Part_" + digits + "|> to assemble"));
    EXPECT_EQ(count_errors(part.errors, K::BadPartTag), 1u);
    // Many actions in one trajectory.
    const ParsedTurn many = turn_with(repeat("[0,0,0,0,0,1],", 1u << 20) + "[0,0,0,0,0,2]");
    EXPECT_TRUE(many.well_formed);
    EXPECT_EQ(many.actions.back()[5], 2.0);
}

// ---------------------------------------------------------------------------------------
// round trip: numbers printed with %.17g read back exactly

std::string g17(double x) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.17g", x);
    return buf;
}

TEST(ActionParser, RoundTripPrintfG17) {
    std::mt19937_64 rng(2024);
    std::uniform_real_distribution<double> uni(-1e4, 1e4);
    std::uniform_real_distribution<double> expo(-30.0, 4.0);
    std::uniform_int_distribution<int> kind(0, 5);
    for (int rep = 0; rep < 200; ++rep) {
        std::vector<std::pair<std::string, std::vector<Action>>> parts;
        const int nparts = 1 + rep % 5;
        std::string plain, turns_text;
        std::vector<std::string> turns;
        for (int p = 0; p < nparts; ++p) {
            std::vector<Action> actions(1 + (rep + p) % 4);
            for (auto& a : actions)
                for (double& x : a) {
                    switch (kind(rng)) {
                        case 0: x = uni(rng); break;
                        case 1: x = (rng() & 1 ? -1 : 1) * std::pow(10.0, expo(rng)); break;
                        case 2: x = std::round(uni(rng)); break;
                        case 3: x = (rng() & 1) ? 1e4 : -1e4; break;
                        case 4: x = (rng() & 1) ? 0.0 : -0.0; break;
                        default: x = std::nextafter(1e4, 0.0) * ((rng() & 1) ? 1 : -1); break;
                    }
                }
            std::string list;
            for (size_t i = 0; i < actions.size(); ++i) {
                list += i ? ", [" : "[";
                for (int k = 0; k < 6; ++k) list += (k ? ", " : "") + g17(actions[i][k]);
                list += "]";
            }
            const std::string id = "Part_" + std::to_string(rng() % 1000);
            plain += block(sel(id, list)) + "\n";
            turns.push_back(cot(sel(id, list)));
            turns_text += turns.back() + "\n";
            parts.emplace_back(id, actions);
        }
        const ParsedResponse rp = parse_plain(plain);
        const ParsedResponse rc = parse_cot(turns);
        const ParsedResponse rt = parse_cot_text(turns_text);
        for (const ParsedResponse* r : {&rp, &rc, &rt}) {
            ASSERT_TRUE(r->errors.empty()) << kinds(r->errors);
            ASSERT_EQ(r->turns.size(), parts.size());
            for (size_t p = 0; p < parts.size(); ++p) {
                const ParsedTurn& t = r->turns[p];
                ASSERT_TRUE(t.well_formed) << kinds(t.errors);
                EXPECT_EQ(t.part_id, parts[p].first);
                ASSERT_EQ(t.actions.size(), parts[p].second.size());
                for (size_t i = 0; i < t.actions.size(); ++i)
                    for (int k = 0; k < 6; ++k) {
                        const double want = parts[p].second[i][k];
                        const double got = t.actions[i][k];
                        EXPECT_EQ(got, want) << g17(want);
                        EXPECT_EQ(std::signbit(got), std::signbit(want)) << g17(want);
                    }
            }
        }
    }
}

}  // namespace
}  // namespace cadmate
