// Runs the built `cadmate` binary (CADMATE_CLI_PATH, or $CADMATE_CLI where the binary was
// moved: the device machine's bundle) with stdout captured, for the CLI tests;
// stderr goes to a per-process file in the temp directory (named by `log`), for diagnostics.
#pragma once

#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

namespace cadmate::test {

// The JSON objects of a JSONL text (what a command printed), blank lines skipped.
inline std::vector<nlohmann::json> json_lines(const std::string& text) {
    std::vector<nlohmann::json> out;
    std::istringstream in(text);
    std::string l;
    while (std::getline(in, l))
        if (!l.empty()) out.push_back(nlohmann::json::parse(l));
    return out;
}

struct CliRun {
    int status = -1;  // exit status; -1 when it did not exit normally
    std::string out;  // stdout
};

inline CliRun run_cli(const std::string& args, const std::string& log = "cadmate-cli-test") {
    const std::filesystem::path err =
        std::filesystem::temp_directory_path() / (log + "-" + std::to_string(::getpid()) + ".err");
    const char* moved = std::getenv("CADMATE_CLI");
    const std::string cmd = std::string(moved && *moved ? moved : CADMATE_CLI_PATH) + " " + args + " 2>>" + err.string();
    CliRun r;
    FILE* p = popen(cmd.c_str(), "r");
    if (!p) return r;
    std::array<char, 65536> buf;
    size_t n;
    while ((n = fread(buf.data(), 1, buf.size(), p)) > 0) r.out.append(buf.data(), n);
    const int st = pclose(p);
    r.status = WIFEXITED(st) ? WEXITSTATUS(st) : -1;
    return r;
}

}  // namespace cadmate::test
