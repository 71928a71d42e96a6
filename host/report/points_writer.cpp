// Vertex-only PLY clouds for --points-out.
#include "report/points_writer.hpp"

#include <bit>
#include <cstring>
#include <filesystem>
#include <fstream>

#include "data/errors.hpp"

namespace cadmate {

void write_cloud_ply(const std::string& path, const Cloud& cloud) {
    std::ofstream f(path, std::ios::binary);
    if (!f) throw DataError(path, "", "cannot open for writing");
    f << "ply\nformat binary_little_endian 1.0\ncomment cadmate eval: normalised sample points\nelement vertex "
      << cloud.size() << "\nproperty float x\nproperty float y\nproperty float z\nend_header\n";
    std::string bytes(cloud.size() * 12, '\0');
    size_t o = 0;
    for (const auto& p : cloud)
        for (int k = 0; k < 3; ++k) {
            // Little endian whatever the host is.
            const uint32_t b = std::bit_cast<uint32_t>(p[k]);
            for (int s = 0; s < 4; ++s) bytes[o++] = char((b >> (8 * s)) & 0xFF);
        }
    f.write(bytes.data(), std::streamsize(bytes.size()));
    if (!f) throw DataError(path, "", "write failed");
}

void write_eval_points(const std::string& dir, const Dataset& ds, const EvalReport& rep, const EvalOptions& opt) {
    namespace fs = std::filesystem;
    for (const EvalRow& row : rep.rows) {
        const fs::path rel(row.id);
        bool safe = !rel.is_absolute() && !rel.empty();
        for (const auto& c : rel) safe = safe && c != "..";
        if (!safe) throw DataError(dir, row.id, "assembly id is not a relative path inside the output folder");
        const fs::path out = fs::path(dir) / rel;
        std::error_code ec;
        fs::create_directories(out, ec);
        if (ec) throw DataError(out.string(), "", "cannot create folder: " + ec.message());
        const Assembly& a = ds.assemblies.at(row.assembly);
        const RowClouds c = row_clouds(a, row, opt);
        for (size_t p = 0; p < a.parts.size(); ++p) {
            write_cloud_ply((out / (a.parts[p].id + ".pred.ply")).string(), c.pred[p]);
            write_cloud_ply((out / (a.parts[p].id + ".gt.ply")).string(), c.gt[p]);
        }
    }
}

}  // namespace cadmate
