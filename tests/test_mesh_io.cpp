// Mesh readers and writers. Expectations are independent of the readers: a unit cube written
// by hand (text) or byte by byte (binary) in every format must come back as 8 vertices,
// 12 triangles, volume 1, closed; broken files must give a DataError naming file and place.
#include <gtest/gtest.h>

#include <bit>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>
#include <vector>

#include "core/mesh.hpp"
#include "data/errors.hpp"
#include "data/mesh_io.hpp"

namespace fs = std::filesystem;
using namespace cadmate;

namespace {

// Corners of the unit cube centred at the origin, OBJ numbering 1..8.
const float kCorner[8][3] = {{-0.5f, -0.5f, -0.5f}, {0.5f, -0.5f, -0.5f}, {0.5f, 0.5f, -0.5f}, {-0.5f, 0.5f, -0.5f},
                             {-0.5f, -0.5f, 0.5f},  {0.5f, -0.5f, 0.5f},  {0.5f, 0.5f, 0.5f},  {-0.5f, 0.5f, 0.5f}};
// Outward (counter-clockwise seen from outside) quads, 0-based.
const int kQuad[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4}, {2, 3, 7, 6}, {0, 4, 7, 3}, {1, 2, 6, 5}};

const char* kCubeObj =
    "# unit cube, quads\n"
    "o cube\n"
    "v -0.5 -0.5 -0.5\n"
    "v 0.5 -0.5 -0.5\n"
    "v 0.5 0.5 -0.5\n"
    "v -0.5 0.5 -0.5\n"
    "v -0.5 -0.5 0.5\n"
    "v 0.5 -0.5 0.5\n"
    "v 0.5 0.5 0.5\n"
    "v -0.5 0.5 0.5\n"
    "vn 0 0 1\n"
    "f 1 4 3 2\n"
    "f 5/1/1 6/1/1 7/1/1 8/1/1\n"
    "f 1//1 2//1 6//1 5//1\n"
    "f 3 4 8 7\n"
    "f -8 -4 -1 -5\n"  // relative indices: 1 5 8 4
    "f 2 3 7 6\n";

const char* kCubePlyAscii =
    "ply\n"
    "format ascii 1.0\n"
    "comment hand-written unit cube\n"
    "element vertex 8\n"
    "property float x\n"
    "property float y\n"
    "property float z\n"
    "element face 6\n"
    "property list uchar int vertex_indices\n"
    "end_header\n"
    "-0.5 -0.5 -0.5\n"
    "0.5 -0.5 -0.5\n"
    "0.5 0.5 -0.5\n"
    "-0.5 0.5 -0.5\n"
    "-0.5 -0.5 0.5\n"
    "0.5 -0.5 0.5\n"
    "0.5 0.5 0.5\n"
    "-0.5 0.5 0.5\n"
    "4 0 3 2 1\n"
    "4 4 5 6 7\n"
    "4 0 1 5 4\n"
    "4 2 3 7 6\n"
    "4 0 4 7 3\n"
    "4 1 2 6 5\n";

struct TempDir {
    fs::path path;
    TempDir() {
        std::random_device rd;
        path = fs::temp_directory_path() / ("cadmate_mesh_test_" + std::to_string(rd()));
        fs::create_directories(path);
    }
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(path, ec);
    }
    std::string file(const std::string& name, const std::string& bytes) const {
        const fs::path p = path / name;
        std::ofstream(p, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
        return p.string();
    }
};

// Byte writers, both endiannesses, independent of the library's.
void put_u32(std::string& s, uint32_t v, bool be = false) {
    for (int k = 0; k < 4; ++k) s += char(be ? (v >> (24 - 8 * k)) & 0xff : (v >> (8 * k)) & 0xff);
}
void put_f32(std::string& s, float f, bool be = false) { put_u32(s, std::bit_cast<uint32_t>(f), be); }
void put_f64(std::string& s, double d, bool be) {
    const uint64_t v = std::bit_cast<uint64_t>(d);
    for (int k = 0; k < 8; ++k) s += char(be ? (v >> (56 - 8 * k)) & 0xff : (v >> (8 * k)) & 0xff);
}
void put_u16(std::string& s, uint16_t v, bool be) {
    if (be) s += char(v >> 8), s += char(v & 0xff);
    else s += char(v & 0xff), s += char(v >> 8);
}

// The 12 triangles of the cube as corner indices (each quad fanned 0-1-2, 0-2-3).
std::vector<std::array<int, 3>> cube_triangles() {
    std::vector<std::array<int, 3>> t;
    for (const auto& q : kQuad) {
        t.push_back({q[0], q[1], q[2]});
        t.push_back({q[0], q[2], q[3]});
    }
    return t;
}

std::string cube_stl_ascii() {
    std::string s = "solid cube\n";
    for (const auto& t : cube_triangles()) {
        s += "  facet normal 0 0 0\n    outer loop\n";
        for (int c : t)
            s += "      vertex " + std::to_string(kCorner[c][0]) + " " + std::to_string(kCorner[c][1]) + " " +
                 std::to_string(kCorner[c][2]) + "\n";
        s += "    endloop\n  endfacet\n";
    }
    return s + "endsolid cube\n";
}

std::string cube_stl_binary(const char* header = "binary cube") {
    std::string s(80, ' ');
    std::memcpy(s.data(), header, std::strlen(header));
    const auto tris = cube_triangles();
    put_u32(s, uint32_t(tris.size()));
    for (const auto& t : tris) {
        for (int k = 0; k < 3; ++k) put_f32(s, 0.0f);
        for (int c : t)
            for (int k = 0; k < 3; ++k) put_f32(s, kCorner[c][k]);
        s += '\0';
        s += '\0';
    }
    return s;
}

// Binary PLY with extra properties and elements the reader must skip: vertex has a double
// normal and uchar colours around x/y/z, face has a float texcoord list and an int flag,
// and an "edge" element and an empty "material" element follow.
std::string cube_ply_binary(bool be) {
    std::string s = std::string("ply\nformat ") + (be ? "binary_big_endian" : "binary_little_endian") +
                    " 1.0\ncomment cube\nobj_info test\n"
                    "element vertex 8\nproperty double nx\nproperty float x\nproperty float y\nproperty float z\n"
                    "property uchar red\nproperty uint8 green\n"
                    "element face 6\nproperty list uchar float texcoord\nproperty list uint8 uint vertex_index\n"
                    "property int flags\n"
                    "element edge 2\nproperty int vertex1\nproperty int vertex2\n"
                    "element material 0\nproperty float shininess\n"
                    "end_header\n";
    for (const auto& c : kCorner) {
        put_f64(s, 0.25, be);
        for (int k = 0; k < 3; ++k) put_f32(s, c[k], be);
        s += char(200);
        s += char(17);
    }
    for (const auto& q : kQuad) {
        s += char(2);
        put_f32(s, 0.5f, be);
        put_f32(s, 0.5f, be);
        s += char(4);
        for (int c : q) put_u32(s, uint32_t(c), be);
        put_u32(s, 0xdeadbeef, be);
    }
    for (int e = 0; e < 2; ++e) {
        put_u32(s, 0, be);
        put_u32(s, 1, be);
    }
    return s;
}

void expect_unit_cube(const Mesh& m) {
    EXPECT_EQ(m.vertices.size(), 8u);
    EXPECT_EQ(m.triangles.size(), 12u);
    EXPECT_NEAR(mesh_signed_volume(m), 1.0, 1e-12);
    const MeshTopology t = mesh_topology(m);
    EXPECT_TRUE(t.closed());
    EXPECT_EQ(t.misoriented_edges, 0u);
    const Aabb b = mesh_bounds(m);
    EXPECT_EQ(b.lo, Eigen::Vector3d::Constant(-0.5));
    EXPECT_EQ(b.hi, Eigen::Vector3d::Constant(0.5));
}

// The DataError message must name the file and contain `where` (a line, element, offset).
void expect_error(const std::string& path, const std::string& where, const std::string& what_part = "") {
    try {
        const Mesh m = load_mesh(path);
        ADD_FAILURE() << path << ": expected a DataError, got a mesh of " << m.triangles.size() << " triangles";
    } catch (const DataError& e) {
        const std::string what = e.what();
        EXPECT_EQ(what.rfind(path + ": ", 0), 0u) << what;
        EXPECT_NE(what.find(where), std::string::npos) << "expected '" << where << "' in: " << what;
        if (!what_part.empty()) EXPECT_NE(what.find(what_part), std::string::npos) << "expected '" << what_part << "' in: " << what;
    }
}

std::string replace(std::string s, const std::string& from, const std::string& to) {
    const size_t at = s.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) s.replace(at, from.size(), to);
    return s;
}

}  // namespace

TEST(MeshIo, ObjCubeWithQuads) {
    TempDir d;
    expect_unit_cube(load_mesh(d.file("cube.obj", kCubeObj)));
}

TEST(MeshIo, StlAsciiCubeIsWelded) {
    TempDir d;
    MeshLoadInfo info;
    expect_unit_cube(load_mesh(d.file("cube.stl", cube_stl_ascii()), &info));
    EXPECT_EQ(info.welded_vertices, 36u - 8u);
}

TEST(MeshIo, StlBinaryCube) {
    TempDir d;
    expect_unit_cube(load_mesh(d.file("cube.stl", cube_stl_binary())));
}

TEST(MeshIo, StlBinaryWhoseHeaderSaysSolid) {
    // Binary detection goes by size, so a binary header starting with "solid" still works.
    TempDir d;
    expect_unit_cube(load_mesh(d.file("cube.STL", cube_stl_binary("solid exported by some CAD tool"))));
}

TEST(MeshIo, PlyAsciiCube) {
    TempDir d;
    expect_unit_cube(load_mesh(d.file("cube.ply", kCubePlyAscii)));
}

TEST(MeshIo, PlyBinaryLittleEndianCube) {
    TempDir d;
    expect_unit_cube(load_mesh(d.file("cube.ply", cube_ply_binary(false))));
}

TEST(MeshIo, PlyBinaryBigEndianCube) {
    TempDir d;
    expect_unit_cube(load_mesh(d.file("cube.ply", cube_ply_binary(true))));
}

TEST(MeshIo, PlyCrlfHeaderAndIntegerCoordinates) {
    std::string s = "ply\r\nformat ascii 1.0\r\nelement vertex 4\r\nproperty short x\r\nproperty int y\r\n"
                    "property char z\r\nelement face 1\r\nproperty list int ushort vertex_index\r\nend_header\r\n"
                    "0 0 0\r\n2 0 0\r\n0 2 0\r\n0 0 -2\r\n3 0 1 2\r\n";
    const Mesh m = parse_mesh_bytes(s, MeshFormat::Ply, "crlf.ply");
    ASSERT_EQ(m.vertices.size(), 4u);
    EXPECT_EQ(m.vertices[3], Eigen::Vector3f(0, 0, -2));
    ASSERT_EQ(m.triangles.size(), 1u);
    EXPECT_EQ(m.triangles[0], (std::array<uint32_t, 3>{0, 1, 2}));
}

TEST(MeshIo, FormatFromExtension) {
    EXPECT_EQ(mesh_format_from_path("a/b.OBJ"), MeshFormat::Obj);
    EXPECT_EQ(mesh_format_from_path("b.stl"), MeshFormat::Stl);
    EXPECT_EQ(mesh_format_from_path("b.Ply"), MeshFormat::Ply);
    EXPECT_THROW(mesh_format_from_path("b.off"), DataError);
    EXPECT_THROW(mesh_format_from_path("noext"), DataError);
}

TEST(MeshIo, MissingFileNamesIt) {
    TempDir d;
    expect_error((d.path / "nope.ply").string(), "cannot open");
}

TEST(MeshIo, DegenerateTrianglesDroppedAndCounted) {
    TempDir d;
    // Extra faces that yield only degenerate triangles: a triangle with a repeated corner (1),
    // a quad of one corner (its fan gives 2), and a 2-corner face (1).
    const std::string obj = std::string(kCubeObj) + "f 1 1 2\nf 3 3 3 3\nf 1 2\n";
    MeshLoadInfo info;
    const Mesh m = load_mesh(d.file("deg.obj", obj), &info);
    expect_unit_cube(m);
    EXPECT_EQ(info.degenerate_dropped, 1u + 2u + 1u);  // f 1 1 2; quad -> 2 triangles; 2-corner face

    const std::string ply = replace(replace(kCubePlyAscii, "element face 6", "element face 7"), "4 1 2 6 5\n",
                                    "4 1 2 6 5\n3 4 4 5\n");
    MeshLoadInfo pinfo;
    expect_unit_cube(parse_mesh_bytes(ply, MeshFormat::Ply, "deg.ply", &pinfo));
    EXPECT_EQ(pinfo.degenerate_dropped, 1u);
}

TEST(MeshIo, AllDegenerateIsAnError) {
    EXPECT_THROW(parse_mesh_bytes("v 0 0 0\nv 1 0 0\nf 1 1 2\n", MeshFormat::Obj, "x.obj"), DataError);
    EXPECT_THROW(parse_mesh_bytes("v 0 0 0\n", MeshFormat::Obj, "x.obj"), DataError);
}

// ---- broken files -------------------------------------------------------------------------

TEST(MeshIo, ObjErrorsNameTheLine) {
    TempDir d;
    expect_error(d.file("idx.obj", replace(kCubeObj, "f 3 4 8 7", "f 3 4 9 7")), "line 15", "out of range");
    expect_error(d.file("rel.obj", replace(kCubeObj, "f -8 -4 -1 -5", "f -9 -4 -1 -5")), "line 16", "out of range");
    expect_error(d.file("zero.obj", replace(kCubeObj, "f 3 4 8 7", "f 3 0 8 7")), "line 15");
    expect_error(d.file("nan.obj", replace(kCubeObj, "v 0.5 0.5 0.5", "v 0.5 nan 0.5")), "line 9", "finite");
    expect_error(d.file("inf.obj", replace(kCubeObj, "v 0.5 0.5 0.5", "v 0.5 1e999 0.5")), "line 9", "finite");
    expect_error(d.file("float.obj", replace(kCubeObj, "v 0.5 0.5 0.5", "v 0.5 1e39 0.5")), "line 9", "finite");
    expect_error(d.file("word.obj", replace(kCubeObj, "v 0.5 0.5 0.5", "v 0.5 abc 0.5")), "line 9", "\"abc\"");
    const std::string obj = kCubeObj;
    expect_error(d.file("trunc.obj", obj.substr(0, obj.find("v -0.5 0.5 0.5") + 9)), "line 10", "3 coordinates");
}

TEST(MeshIo, ObjGroupsMaterialsAndTagsDoNotDisturbFacesOrLines) {
    // Groups and materials split tinyobjloader's shapes; tag lines ("t") are a tinyobjloader
    // extension that reserves ~350 KB each. None of it may change the faces or line numbers.
    std::string obj = std::string("mtllib none.mtl\n") + kCubeObj;
    obj = replace(obj, "f 3 4 8 7\n", "g side\nusemtl red\ns 1\nf 3 4 8 7\nl 1 2\np 3\nvt 0.5 0.5\n");
    for (int i = 0; i < 2000; ++i) obj += "t crease 8192/8192/8192\n";
    expect_unit_cube(parse_mesh_bytes(obj, MeshFormat::Obj, "groups.obj"));
    TempDir d;
    expect_error(d.file("g.obj", replace(obj, "f 2 3 7 6", "f 2 3 7 60")), "line 24", "out of range");
}

TEST(MeshIo, StlErrors) {
    TempDir d;
    const std::string ascii = cube_stl_ascii();
    const size_t cut = ascii.rfind('\n', ascii.size() / 2) + 1;  // after a whole line
    expect_error(d.file("trunc.stl", ascii.substr(0, cut)), "line ", "unexpected end of file");
    expect_error(d.file("mid.stl", ascii.substr(0, ascii.find("endfacet", 200) + 6)), "line ", "\"endfac\"");
    expect_error(d.file("word.stl", replace(ascii, "endloop", "endlop")), "line 7", "\"endlop\"");
    expect_error(d.file("nan.stl", replace(ascii, "vertex -0.500000", "vertex nan")), "line 4", "finite");

    const std::string bin = cube_stl_binary();
    expect_error(d.file("btrunc.stl", bin.substr(0, bin.size() - 7)), "byte offset 80", "needs 684 bytes");
    std::string lying = bin;
    for (int k = 0; k < 4; ++k) lying[80 + k] = char(0xff);  // 4 billion triangles
    expect_error(d.file("lying.stl", lying), "byte offset 80", "4294967295");
    std::string nan = bin;
    const float qnan = std::numeric_limits<float>::quiet_NaN();
    std::memcpy(nan.data() + 84 + 50 * 3 + 12 + 4, &qnan, 4);  // triangle 3, first corner, y
    expect_error(d.file("bnan.stl", nan), "triangle 3 (byte offset 246)", "finite");
    expect_error(d.file("short.stl", "hello"), "short.stl: byte offset 0");
}

TEST(MeshIo, PlyAsciiErrors) {
    TempDir d;
    const std::string ply = kCubePlyAscii;
    expect_error(d.file("trunc.ply", ply.substr(0, ply.size() - 6)), "line 24", "face 5");
    expect_error(d.file("idx.ply", replace(ply, "4 2 3 7 6", "4 2 3 8 6")), "line 22", "face 3: vertex index 8 out of range");
    expect_error(d.file("neg.ply", replace(ply, "4 2 3 7 6", "4 2 -1 7 6")), "line 22", "out of range");
    expect_error(d.file("nan.ply", replace(ply, "0.5 0.5 0.5", "0.5 inf 0.5")), "line 17", "finite");
    expect_error(d.file("count.ply", replace(ply, "4 2 3 7 6", "300 2 3 7 6")), "line 22", "does not fit type uchar");
    expect_error(d.file("huge.ply", replace(ply, "element vertex 8", "element vertex 4000000000")), "line 4",
                 "only");
    expect_error(d.file("bigface.ply", replace(ply, "element face 6", "element face 999999999999")), "line 8", "only");
    expect_error(d.file("extra.ply", ply + "1 2 3\n"), "line 25", "after the last element");
    expect_error(d.file("nohdr.ply", ply.substr(0, 60)), "line ", "end_header");
    expect_error(d.file("magic.ply", "plx\n" + ply.substr(4)), "line 1", "not a PLY");
    expect_error(d.file("type.ply", replace(ply, "property float y", "property flot y")), "line 6", "unknown type");
    expect_error(d.file("noz.ply", replace(ply, "property float z", "property float w")), "line 4", "x, y and z");
    expect_error(d.file("noface.ply", replace(ply, "vertex_indices", "corners")), "line 8", "vertex_indices");
    expect_error(d.file("fmt.ply", replace(ply, "format ascii 1.0", "format ascii 2.0")), "line 2", "version");
}

TEST(MeshIo, PlyBinaryErrors) {
    TempDir d;
    for (const bool be : {false, true}) {
        const std::string ply = cube_ply_binary(be);
        const std::string tag = be ? "be" : "le";
        // Cut inside the last face (face 5): the edge element (16 bytes) and 10 bytes of the face.
        expect_error(d.file("trunc_" + tag + ".ply", ply.substr(0, ply.size() - 26)), "face 5 (byte offset",
                     "runs past the end of the file");
        expect_error(d.file("trunc1_" + tag + ".ply", ply.substr(0, ply.size() - 16 - 2)), "face 5 (byte offset",
                     "unexpected end of file");
        // Cut inside the edges: refused by the size check before reading them.
        expect_error(d.file("trunc2_" + tag + ".ply", ply.substr(0, ply.size() - 3)), "element edge (byte offset",
                     "only 13 bytes follow");
        // A face list claiming 200 corners.
        std::string big = ply;
        const size_t body = ply.find("end_header\n") + 11;
        const size_t face0 = body + 8 * (8 + 12 + 2);
        ASSERT_EQ(big[face0 + 9], char(4));
        big[face0 + 9] = char(200);
        expect_error(d.file("list_" + tag + ".ply", big), "face 0 (byte offset " + std::to_string(face0 + 9) + ")",
                     "runs past the end");
        // An index out of range.
        std::string idx = ply;
        const size_t corner = face0 + 10;
        idx[corner + (be ? 3 : 0)] = char(8);
        expect_error(d.file("idx_" + tag + ".ply", idx), "face 0 (byte offset", "vertex index 8 out of range");
        // A NaN coordinate in vertex 2.
        std::string nan = ply;
        const size_t v2y = body + 2 * 22 + 8 + 4;
        const std::string qnan = [&] {
            std::string s;
            put_f32(s, std::numeric_limits<float>::quiet_NaN(), be);
            return s;
        }();
        nan.replace(v2y, 4, qnan);
        expect_error(d.file("nan_" + tag + ".ply", nan), "vertex 2 (byte offset " + std::to_string(body + 2 * 22) + ")",
                     "finite");
        // A lying count must be refused before anything is reserved.
        expect_error(d.file("lie_" + tag + ".ply", replace(ply, "element face 6", "element face 4294967295")),
                     "element face", "only");
        expect_error(d.file("tail_" + tag + ".ply", ply + "xyz"), "byte offset " + std::to_string(ply.size()),
                     "3 bytes after the last element");
    }
}

// The layout write_mesh and the real data use (float x/y/z, list uchar int) has its own
// reading loop: the same checks must hold there.
TEST(MeshIo, PlyPlainLayoutErrors) {
    TempDir d;
    const Mesh cube = parse_mesh_bytes(kCubeObj, MeshFormat::Obj, "cube.obj");
    const std::string path = (d.path / "plain.ply").string();
    write_mesh(path, cube);
    std::ifstream in(path, std::ios::binary);
    const std::string plain((std::istreambuf_iterator<char>(in)), {});
    const size_t body = plain.find("end_header\n") + 11;
    const size_t faces = body + 8 * 12;
    ASSERT_EQ(plain.size(), faces + 12 * 13);
    expect_unit_cube(parse_mesh_bytes(plain, MeshFormat::Ply, "plain.ply"));

    std::string idx = plain;
    idx[faces + 13 * 4 + 1 + 4] = char(8);  // face 4, second corner
    expect_error(d.file("p_idx.ply", idx), "face 4 (byte offset " + std::to_string(faces + 13 * 4) + ")",
                 "vertex index 8 out of range (8 vertices)");
    std::string neg = plain;
    for (int k = 0; k < 4; ++k) neg[faces + 13 * 2 + 1 + k] = char(0xff);  // face 2, first corner = -1
    expect_error(d.file("p_neg.ply", neg), "face 2 (byte offset", "vertex index -1 out of range");
    std::string nan = plain;
    nan.replace(body + 12 * 5 + 8, 4, std::string("\x00\x00\xc0\x7f", 4));  // vertex 5, z = NaN
    expect_error(d.file("p_nan.ply", nan), "vertex 5 (byte offset " + std::to_string(body + 60) + ")", "finite");
    std::string quad = plain;
    quad[faces + 13 * 11] = char(4);  // the last face claims 4 corners: 4 bytes short
    expect_error(d.file("p_quad.ply", quad), "face 11 (byte offset", "runs past the end");
    expect_error(d.file("p_trunc.ply", plain.substr(0, plain.size() - 13)),
                 "face 11 (byte offset " + std::to_string(faces + 13 * 11) + ")", "unexpected end of file");
    std::string big = plain;
    big.replace(big.find("element face 12"), 15, "element face 13");
    expect_error(d.file("p_count.ply", big), "face 12 (byte offset", "unexpected end of file");
    std::string lie = plain;  // more faces than even 1-byte lists could fill
    lie.replace(lie.find("element face 12"), 15, "element face 157");
    expect_error(d.file("p_lie.ply", lie), "element face (byte offset", "header says 157 face elements");
}

// Every truncation of every format either loads a valid mesh or throws DataError.
TEST(MeshIo, EveryTruncationIsHandled) {
    const std::vector<std::pair<std::string, MeshFormat>> files = {
        {kCubeObj, MeshFormat::Obj},          {cube_stl_ascii(), MeshFormat::Stl},
        {cube_stl_binary(), MeshFormat::Stl}, {kCubePlyAscii, MeshFormat::Ply},
        {cube_ply_binary(false), MeshFormat::Ply}, {cube_ply_binary(true), MeshFormat::Ply}};
    for (const auto& [bytes, fmt] : files) {
        for (size_t n = 0; n < bytes.size(); ++n) {
            try {
                const Mesh m = parse_mesh_bytes(std::string_view(bytes).substr(0, n), fmt, "t");
                for (const auto& t : m.triangles)
                    for (uint32_t v : t) ASSERT_LT(v, m.vertices.size());
            } catch (const DataError& e) {
                ASSERT_EQ(std::string(e.what()).rfind("t: ", 0), 0u);
            }
        }
    }
}

// ---- writing --------------------------------------------------------------------------------

namespace {
Mesh awkward_mesh() {
    // Floats whose shortest decimal form is long, plus signed zero and tiny values.
    Mesh m;
    m.vertices = {{0.1f, -0.0f, 1e-7f}, {123456.789f, 3.14159274f, -2.5e-38f}, {1.0f / 3.0f, 7.0f, -1e30f},
                  {std::nextafter(1.0f, 2.0f), 0.3f, 5.0f}};
    m.triangles = {{0, 1, 2}, {0, 2, 3}, {1, 3, 2}, {0, 3, 1}};
    return m;
}
}  // namespace

TEST(MeshIo, WriteReadRoundTripIsExact) {
    TempDir d;
    const Mesh m = awkward_mesh();
    for (const char* name : {"m.obj", "m.ply"}) {
        const std::string path = (d.path / name).string();
        write_mesh(path, m);
        const Mesh r = load_mesh(path);
        ASSERT_EQ(r.vertices.size(), m.vertices.size()) << name;
        for (size_t i = 0; i < m.vertices.size(); ++i)
            for (int k = 0; k < 3; ++k)
                EXPECT_EQ(std::bit_cast<uint32_t>(r.vertices[i][k]), std::bit_cast<uint32_t>(m.vertices[i][k]))
                    << name << " vertex " << i;
        EXPECT_EQ(r.triangles, m.triangles) << name;
    }
}

TEST(MeshIo, WriteStlKeepsEveryCorner) {
    // STL has no shared vertices: compare triangle corners by coordinates.
    TempDir d;
    const Mesh m = awkward_mesh();
    const std::string path = (d.path / "m.stl").string();
    write_mesh(path, m);
    const Mesh r = load_mesh(path);
    EXPECT_EQ(r.vertices.size(), m.vertices.size());
    ASSERT_EQ(r.triangles.size(), m.triangles.size());
    for (size_t t = 0; t < m.triangles.size(); ++t)
        for (int c = 0; c < 3; ++c) EXPECT_EQ(r.vertices[r.triangles[t][c]], m.vertices[m.triangles[t][c]]);
    EXPECT_EQ(fs::file_size(path), 84u + 50u * m.triangles.size());
}

TEST(MeshIo, WriteCubeInEveryFormatReloadsAsCube) {
    TempDir d;
    const Mesh cube = load_mesh(d.file("cube.obj", kCubeObj));
    for (const char* name : {"c.obj", "c.stl", "c.ply"}) {
        const std::string path = (d.path / name).string();
        write_mesh(path, cube);
        expect_unit_cube(load_mesh(path));
    }
}

TEST(MeshIo, WriteRefusesBadMeshesAndPaths) {
    TempDir d;
    Mesh bad;
    bad.vertices = {{0, 0, 0}};
    bad.triangles = {{0, 0, 1}};
    EXPECT_THROW(write_mesh((d.path / "bad.ply").string(), bad), DataError);
    EXPECT_THROW(write_mesh((d.path / "x.off").string(), awkward_mesh()), DataError);
    EXPECT_THROW(write_mesh((d.path / "no/such/dir/x.ply").string(), awkward_mesh()), DataError);
}
