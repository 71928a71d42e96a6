// Rollouts JSONL of SPEC 9: one rollout per line,
// {"assembly": id, "group": str, "rollout": int, "mode": "cot"|"plain", "turns": [str] | "text": str,
//  "token_ids": [...], "logprobs": [...]}.
// A bad line becomes a record with `error` set (naming the line and field); it never stops
// the batch.
#pragma once

#include <istream>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>
#include <vector>

#include "parse/action_parser.hpp"

namespace cadmate {

struct RolloutRecord {
    size_t line = 0;            // 1-based line number in the input
    std::string assembly;
    std::string group;          // defaults to the assembly id
    long long rollout = 0;      // defaults to the record's index within its group
    bool has_rollout = false;
    ResponseMode mode = ResponseMode::Plain;
    bool has_turns = false;     // `turns` given (else `text`)
    std::vector<std::string> turns;
    std::string text;
    nlohmann::json passthrough = nlohmann::json::object();  // token_ids, logprobs, copied to the output
    std::string error;          // non-empty: the line is bad and is not scored
};

// Parses one line; `source` names the file in error messages.
RolloutRecord parse_rollout_line(std::string_view line, size_t line_no, const std::string& source);

// Reads every non-blank line of a JSONL stream; fills default rollout indices per group.
std::vector<RolloutRecord> read_rollouts(std::istream& in, const std::string& source);
std::vector<RolloutRecord> read_rollouts_file(const std::string& path);  // throws DataError if unreadable

// Parses the record's response text(s) in its mode.
ParsedResponse parse_record(const RolloutRecord& record);

}  // namespace cadmate
