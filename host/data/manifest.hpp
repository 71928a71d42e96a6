// manifest.jsonl: one {"id": ..., "path": ...} object per line. Bad lines are reported per
// line ("manifest.jsonl:<line>") and the others are used.
#pragma once

#include <map>
#include <string>
#include <vector>

namespace cadmate::detail {

struct ManifestEntry {
    std::string id;
    std::string path;  // relative to the dataset root (absolute paths are used as they are)
    size_t line = 0;
};

// Parses manifest text; `file` names it in messages. Errors go to `failed` keyed
// "manifest.jsonl:<line>" (duplicate ids included: the first line wins).
std::vector<ManifestEntry> parse_manifest(const std::string& text, const std::string& file,
                                          std::map<std::string, std::string>& failed);

}  // namespace cadmate::detail
