// Tokens of the action language (SPEC 3): the grammar's tags, the Select keyword and
// decimal numbers. Each recogniser looks at one position and a bounded number of bytes
// after it (a number reads its own digits), so drivers that call them at increasing
// positions stay linear.
#pragma once

#include <cstddef>
#include <string_view>

namespace cadmate::parse_detail {

// The tags of the grammar. <|Part_N|> is not one of them: it may appear in TEXT.
enum class Tag : unsigned char {
    None,
    Desc,      // <description>
    DescEnd,   // </description>
    Cons,      // <constraint>
    ConsEnd,   // </constraint>
    Traj,      // <trajectory>
    TrajEnd,   // </trajectory>
    BeginAct,  // <|begin_of_action|>
    EndAct,    // <|end_of_action|>
};

std::string_view tag_text(Tag t);
inline size_t tag_len(Tag t) { return tag_text(t).size(); }
// The grammar tag starting at s[i] (exact, case-sensitive), Tag::None if none.
Tag tag_at(std::string_view s, size_t i);

inline constexpr std::string_view kSelect = "Select";
inline constexpr std::string_view kPartOpen = "<|Part_";
// "Select" at s[i] as a whole word: not followed by a letter, digit or '_'.
bool select_at(std::string_view s, size_t i);

struct NumberScan {
    enum Status { Ok, Bad, OutOfRange } status = Bad;
    size_t end = 0;       // Ok: one past the number
    double value = 0.0;   // Ok: finite, |value| <= kMaxMagnitude
    bool overflow = false;  // OutOfRange: the literal does not even fit a double
};
inline constexpr double kMaxMagnitude = 1e4;
// NUM := [+-]? ( DIGITS ( . DIGITS? )? | . DIGITS ) ( [eE] [+-]? DIGITS )?
// A match must not run on into [0-9A-Za-z._+-] ("1.2.3", "0x1f", "1e", "nan" are Bad).
// Literals too small for a double (1e-400) read as a signed zero: they are in range.
NumberScan scan_number(std::string_view s, size_t i);

}  // namespace cadmate::parse_detail
