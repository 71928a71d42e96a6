// libFuzzer target for the mesh readers: the first byte picks the format (OBJ, STL, PLY),
// the rest is the file. A DataError is the expected answer to bad input; anything else
// (crash, sanitizer report, other exception, an index past the vertex array) is a bug.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <string_view>

#include "data/errors.hpp"
#include "data/mesh_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
    if (size < 1) return 0;
    static const cadmate::MeshFormat formats[] = {cadmate::MeshFormat::Obj, cadmate::MeshFormat::Stl,
                                                  cadmate::MeshFormat::Ply};
    const cadmate::MeshFormat fmt = formats[data[0] % 3];
    const std::string_view bytes(reinterpret_cast<const char*>(data) + 1, size - 1);
    try {
        cadmate::MeshLoadInfo info;
        const cadmate::Mesh m = cadmate::parse_mesh_bytes(bytes, fmt, "fuzz", &info);
        if (m.triangles.empty()) std::abort();  // parse_mesh_bytes promises at least one triangle
        for (const auto& t : m.triangles)
            for (const uint32_t v : t)
                if (v >= m.vertices.size()) std::abort();
        for (const auto& v : m.vertices)
            if (!v.allFinite()) std::abort();
    } catch (const cadmate::DataError&) {
    }
    return 0;
}
