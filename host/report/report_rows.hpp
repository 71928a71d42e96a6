// The rows of `cadmate report`: one per line of a rewards JSONL (SPEC 9), with the fields a
// person scans (reward, its components, passed, the first contact, errors). Reading never
// throws: a line that is not a rewards object becomes a row carrying the reason.
#pragma once

#include <string>
#include <vector>

namespace cadmate {

struct ReportRow {
    size_t line = 0;          // 1-based line of the rewards file
    size_t rollout_line = 0;  // its "line" field: the line of the rollouts JSONL it scores (0 = unknown)
    std::string assembly, group;
    long long rollout = 0;
    bool scored = false;  // reward is a number (bad input lines have "reward": null)
    double reward = 0, spatial = 0, collision_free = 0, format = 0, advantage = 0;
    bool passed = false;
    std::string collisions;       // "on" | "off" | ""
    std::string first_contact;    // "Part_3 hit Part_1 (action 2, s 0.40, depth 0.031)" or ""
    std::string contact_part, contact_with;  // the same contact as data ("" = none)
    size_t contact_action = 0;    // 0-based, as in the JSONL
    double contact_s = 0;
    double eps = 0.01;            // the line's collision tolerance ("eps" when collisions are on)
    std::vector<std::string> errors;
    std::string reference_image;  // paths relative to the report folder ("" = none)
    std::vector<std::string> images;
    std::string contact_image;    // the state at the first contact, collision in red
};

ReportRow parse_rewards_line(const std::string& text, size_t line_no);

// Every non-blank line of the file. Throws std::runtime_error naming the path when it
// cannot be opened.
std::vector<ReportRow> read_rewards_rows(const std::string& path);

}  // namespace cadmate
