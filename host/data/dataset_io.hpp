// Reading and writing datasets in the cadmate-assembly/1 format (SPEC 2).
//
// load_dataset never throws for a bad assembly: it records the error (file + field) in
// Dataset::failed and goes on, so one broken assembly does not stop a batch. It throws
// DataError only when the root itself cannot be read (missing folder, unreadable manifest line
// is recorded per line in `failed` under "manifest.jsonl:<line>").
#pragma once

#include <string>
#include <vector>

#include "data/assembly.hpp"
#include "data/mesh_io.hpp"

namespace cadmate {

struct LoadOptions {
    bool load_meshes = true;       // false: parse and validate JSON only (mesh files must exist)
    double pose_tolerance = 1e-6;  // |initial + sum(trajectory) - final| per component
};

Dataset load_dataset(const std::string& root, const LoadOptions& options = {});

// Load and validate one assembly folder (holding assembly.json). Throws DataError with the
// file and field on the first error; appends warnings ("<file>: <message>") to `warnings`.
Assembly load_assembly(const std::string& dir, std::vector<std::string>& warnings,
                       const LoadOptions& options = {});

// Validate an in-memory assembly against SPEC 2 (the checks load_assembly applies after
// parsing). Throws DataError naming `file` and the field.
void validate_assembly(const Assembly& a, const std::string& file, std::vector<std::string>& warnings,
                       double pose_tolerance = 1e-6);

// Write assemblies under root: root/<id>/assembly.json, root/<id>/<part.mesh_path> from
// part.mesh, and root/manifest.jsonl. Creates folders as needed.
void write_dataset(const std::string& root, const std::vector<Assembly>& assemblies);
void write_assembly(const std::string& dir, const Assembly& a);

}  // namespace cadmate
