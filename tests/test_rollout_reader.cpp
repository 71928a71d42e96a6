// Rollouts JSONL (SPEC 9): every bad-line class names the line and field; defaults.
#include <gtest/gtest.h>

#include <sstream>

#include "parse/rollout_reader.hpp"

using namespace cadmate;

static std::string err(const std::string& line) { return parse_rollout_line(line, 7, "r.jsonl").error; }

TEST(RolloutReader, BadLinesNameLineAndField) {
    EXPECT_NE(err("{not json").find("r.jsonl: line 7: malformed JSON"), std::string::npos);
    EXPECT_NE(err("[1,2]").find("r.jsonl: line 7: expected a JSON object"), std::string::npos);
    EXPECT_NE(err(R"({"text": "x"})").find("line 7: assembly: missing"), std::string::npos);
    EXPECT_NE(err(R"({"assembly": 3, "text": "x"})").find("assembly: expected a non-empty string"), std::string::npos);
    EXPECT_NE(err(R"({"assembly": "a"})").find("turns: missing"), std::string::npos);
    EXPECT_NE(err(R"({"assembly": "a", "text": "x", "turns": []})").find("not both"), std::string::npos);
    EXPECT_NE(err(R"({"assembly": "a", "turns": ["x", 5]})").find("turns[1]: expected a string"), std::string::npos);
    EXPECT_NE(err(R"({"assembly": "a", "text": "x", "mode": "multi"})").find("mode: expected"), std::string::npos);
    EXPECT_NE(err(R"({"assembly": "a", "text": "x", "rollout": 1.5})").find("rollout: expected an integer"),
              std::string::npos);
    // Beyond 2^53 an index would not come back as written (wrapping above 2^63, or the next
    // default index overflowing): refused, naming the field.
    for (const char* big : {"18446744073709551615", "9223372036854775807", "9007199254740993", "-9007199254740993"})
        EXPECT_NE(err(std::string(R"({"assembly": "a", "text": "x", "rollout": )") + big + "}").find("rollout: expected an integer"),
                  std::string::npos) << big;
    EXPECT_EQ(err(R"({"assembly": "a", "text": "x", "rollout": 9007199254740992})"), "");
    EXPECT_EQ(err(R"({"assembly": "a", "text": "x", "rollout": -3})"), "");
    EXPECT_NE(err(R"({"assembly": "a", "text": "x", "group": 1})").find("group: expected a string"), std::string::npos);
    EXPECT_EQ(err(R"({"assembly": "a", "text": "x"})"), "");
}

TEST(RolloutReader, DefaultsModeGroupAndRolloutNumbers) {
    std::istringstream in(R"({"assembly": "a", "text": "x"}

{"assembly": "a", "turns": ["t"]}
{"assembly": "b", "group": "g", "rollout": 5, "text": "y", "token_ids": [1, 2], "logprobs": [-0.5, -0.25]}
{"assembly": "b", "group": "g", "text": "z"}
oops
)");
    const auto rs = read_rollouts(in, "r.jsonl");
    ASSERT_EQ(rs.size(), 5u);
    EXPECT_EQ(rs[0].mode, ResponseMode::Plain);
    EXPECT_EQ(rs[0].group, "a");
    EXPECT_EQ(rs[0].rollout, 0);
    EXPECT_EQ(rs[1].mode, ResponseMode::Cot);
    EXPECT_EQ(rs[1].line, 3u);  // blank lines are skipped but counted
    EXPECT_EQ(rs[1].rollout, 1);
    EXPECT_EQ(rs[2].rollout, 5);
    EXPECT_EQ(rs[2].passthrough["token_ids"], nlohmann::json::array({1, 2}));
    EXPECT_EQ(rs[3].rollout, 6);  // after the explicit 5 of its group
    EXPECT_NE(rs[4].error.find("line 6"), std::string::npos);
}
