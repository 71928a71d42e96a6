// Dataset loading, validation and writing (SPEC 2). Every bad assembly is built by breaking
// one rule in a good one; the expectation is the field path named in the error, and the good
// assemblies beside it must still load. The real data is checked against the numbers its
// converter stored in each assembly.json (`checks`), read here with nlohmann directly.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <set>

#include "data/dataset_io.hpp"
#include "data/errors.hpp"

namespace fs = std::filesystem;
using namespace cadmate;
using json = nlohmann::json;

namespace {

struct TempDir {
    fs::path path;
    TempDir() {
        std::random_device rd;
        path = fs::temp_directory_path() / ("cadmate_dataset_test_" + std::to_string(rd()) + std::to_string(rd()));
        fs::create_directories(path);
    }
    ~TempDir() {
        std::error_code ec;
        fs::remove_all(path, ec);
    }
    std::string str() const { return path.string(); }
};

// An axis-aligned box centred at the origin, outward-facing, closed.
std::shared_ptr<Mesh> box(float hx, float hy, float hz) {
    auto m = std::make_shared<Mesh>();
    for (int i = 0; i < 8; ++i) {
        const float x = (i == 1 || i == 2 || i == 5 || i == 6) ? hx : -hx;
        const float y = (i == 2 || i == 3 || i == 6 || i == 7) ? hy : -hy;
        const float z = i >= 4 ? hz : -hz;
        m->vertices.emplace_back(x, y, z);
    }
    const uint32_t q[6][4] = {{0, 3, 2, 1}, {4, 5, 6, 7}, {0, 1, 5, 4}, {2, 3, 7, 6}, {0, 4, 7, 3}, {1, 2, 6, 5}};
    for (const auto& f : q) {
        m->triangles.push_back({f[0], f[1], f[2]});
        m->triangles.push_back({f[0], f[2], f[3]});
    }
    return m;
}

// Normalised (assembled box [-5, 5]^3), every mesh closed and centred: loads without warnings.
Assembly good_assembly(const std::string& id) {
    Assembly a;
    a.id = id;
    a.base = "Part_0";
    const auto slab = box(5, 5, 1);
    const auto cube = box(1, 1, 1);
    Part base{"Part_0", "parts/base.ply", slab, {0, 0, -4, 0, 0, 0}, {0, 0, -4, 0, 0, 0}, true, {}};
    // Awkward decimals so the JSON round trip is tested on numbers that are not short.
    Part p1{"Part_1", "parts/cube.obj", cube, {3.1, 0.7, 8.3, 0, 0, 0.5}, {0, 0, 4, 0, 0, 0}, true,
            {{-3.1, -0.7, 0, 0, 0, -0.25}, {0, 0, -4.3, 0, 0, -0.25}}};
    Part p2{"Part_2", "parts/cube.obj", cube, {3, 3, 7, 0.1, 0, 0}, {3, 3, 0, 0.1, 0, 0}, true,
            {{0, 0, -7, 0, 0, 0}}};
    p2.final_pose[3] = p2.initial_pose[3] = 0.0;  // keep the assembled box exactly [-5, 5]^3
    a.parts = {base, p1, p2};
    a.has_order = true;
    a.order = {"Part_2", "Part_1"};
    a.images = {{"reference", "images/reference.png"}};
    return a;
}

void expect_same(const Assembly& got, const Assembly& want) {
    EXPECT_EQ(got.id, want.id);
    EXPECT_EQ(got.base, want.base);
    EXPECT_EQ(got.has_order, want.has_order);
    EXPECT_EQ(got.order, want.order);
    EXPECT_EQ(got.images, want.images);
    EXPECT_EQ(got.overlap_flag, want.overlap_flag);
    ASSERT_EQ(got.parts.size(), want.parts.size());
    for (size_t i = 0; i < want.parts.size(); ++i) {
        const Part& g = got.parts[i];
        const Part& w = want.parts[i];
        EXPECT_EQ(g.id, w.id);
        EXPECT_EQ(g.mesh_path, w.mesh_path);
        EXPECT_EQ(g.initial_pose, w.initial_pose);  // bit-exact: JSON numbers must round-trip
        EXPECT_EQ(g.final_pose, w.final_pose);
        EXPECT_EQ(g.has_trajectory, w.has_trajectory);
        EXPECT_EQ(g.trajectory, w.trajectory);
        ASSERT_TRUE(g.mesh);
        EXPECT_EQ(g.mesh->vertices, w.mesh->vertices);
        EXPECT_EQ(g.mesh->triangles, w.mesh->triangles);
    }
}

json read_json(const fs::path& p) {
    std::ifstream in(p);
    return json::parse(in);
}
void write_text(const fs::path& p, const std::string& s) { std::ofstream(p, std::ios::binary) << s; }
void write_json(const fs::path& p, const json& j) { write_text(p, j.dump(1)); }

std::string failure(const Dataset& ds, const std::string& key) {
    const auto it = ds.failed.find(key);
    return it == ds.failed.end() ? "(not in failed)" : it->second;
}

bool any_warning(const Dataset& ds, const std::vector<std::string>& parts) {
    for (const auto& w : ds.warnings) {
        bool all = true;
        for (const auto& p : parts) all = all && w.find(p) != std::string::npos;
        if (all) return true;
    }
    return false;
}

std::string dump_warnings(const Dataset& ds) {
    std::string s;
    for (const auto& w : ds.warnings) s += "  " + w + "\n";
    return s;
}

}  // namespace

TEST(Dataset, WriteLoadRoundTripIsExact) {
    TempDir d;
    Assembly a = good_assembly("alpha");
    Assembly b = good_assembly("source/beta");  // ids with slashes become nested folders
    b.overlap_flag = true;
    b.has_order = false;
    b.order.clear();
    b.images.clear();
    b.parts[1].has_trajectory = false;
    b.parts[1].trajectory.clear();
    b.parts[0].has_trajectory = false;
    b.parts[2].mesh_path = "parts/other.ply";
    b.parts[2].mesh = box(1, 1, 1);
    b.parts[2].initial_pose = {1.0 / 3.0, -0.1, 1e-300, 0, 0, 0};
    b.parts[2].trajectory = {{3 - 1.0 / 3.0, 3.1, 0, 0, 0, 0}, {0, 0, -1e-300, 0, 0, 0}};
    b.parts[2].final_pose = {3, 3, 0, 0, 0, 0};
    write_dataset(d.str(), {a, b});
    EXPECT_TRUE(fs::exists(d.path / "source/beta/parts/other.ply"));

    const Dataset ds = load_dataset(d.str());
    EXPECT_TRUE(ds.failed.empty()) << (ds.failed.empty() ? "" : ds.failed.begin()->second);
    EXPECT_TRUE(ds.warnings.empty()) << dump_warnings(ds);
    ASSERT_EQ(ds.assemblies.size(), 2u);
    expect_same(ds.assemblies[0], a);
    expect_same(ds.assemblies[1], b);
    EXPECT_EQ(ds.assemblies[1].dir, (d.path / "source/beta").string());
    ASSERT_NE(ds.find("source/beta"), nullptr);
    EXPECT_EQ(ds.find("source/beta")->id, "source/beta");
    EXPECT_EQ(ds.find("nope"), nullptr);
    // Parts naming the same mesh file share one Mesh.
    EXPECT_EQ(ds.assemblies[0].parts[1].mesh, ds.assemblies[0].parts[2].mesh);
    EXPECT_NE(ds.assemblies[1].parts[1].mesh, ds.assemblies[1].parts[2].mesh);

    // A second write of what was loaded gives the same files byte for byte.
    TempDir d2;
    write_dataset(d2.str(), ds.assemblies);
    for (const char* f : {"manifest.jsonl", "alpha/assembly.json", "source/beta/assembly.json", "alpha/parts/cube.obj"}) {
        std::ifstream x(d.path / f), y(d2.path / f);
        const std::string sx((std::istreambuf_iterator<char>(x)), {}), sy((std::istreambuf_iterator<char>(y)), {});
        EXPECT_EQ(sx, sy) << f;
    }
}

TEST(Dataset, AssemblyJsonIsPrettyWithTwoSpaces) {
    TempDir d;
    write_assembly(d.str(), good_assembly("x"));
    std::ifstream in(d.path / "assembly.json");
    std::string first, second;
    std::getline(in, first);
    std::getline(in, second);
    EXPECT_EQ(first, "{");
    EXPECT_EQ(second, "  \"format\": \"cadmate-assembly/1\",");
    std::vector<std::string> w;
    const Assembly back = load_assembly(d.str(), w);
    expect_same(back, good_assembly("x"));
}

// One bad assembly per rule; each error must name the file and the exact field.
TEST(Dataset, EveryRuleNamesItsField) {
    struct Case {
        std::string id;
        std::function<void(json&, const fs::path& dir)> breakit;
        std::string where;  // field path (or "line N") expected right after the file name
        std::string text;   // expected in the message
    };
    const std::vector<Case> cases = {
        {"format", [](json& j, auto&) { j["format"] = "cadmate-assembly/2"; }, "format", "cadmate-assembly/1"},
        {"no_format", [](json& j, auto&) { j.erase("format"); }, "format", "missing"},
        {"id_type", [](json& j, auto&) { j["id"] = 5; }, "id", "expected a string, got 5"},
        {"id_mismatch", [](json& j, auto&) { j["id"] = "someone_else"; }, "id", "does not match the manifest id"},
        {"base_unknown", [](json& j, auto&) { j["base"] = "Part_9"; }, "base", "\"Part_9\" is not the id of a part"},
        {"base_type", [](json& j, auto&) { j["base"] = json::array(); }, "base", "expected a string"},
        {"parts_empty", [](json& j, auto&) { j["parts"] = json::array(); }, "parts", "at least one part"},
        {"parts_type", [](json& j, auto&) { j["parts"] = json::object(); }, "parts", "expected an array"},
        {"part_type", [](json& j, auto&) { j["parts"][1] = "Part_1"; }, "parts[1]", "expected an object"},
        {"part_id_form", [](json& j, auto&) { j["parts"][1]["id"] = "part1"; }, "parts[1].id", "Part_<n>"},
        {"part_id_zero", [](json& j, auto&) { j["parts"][1]["id"] = "Part_01"; }, "parts[1].id", "leading zeros"},
        {"part_id_dup", [](json& j, auto&) { j["parts"][2]["id"] = "Part_1"; }, "parts[2].id", "duplicate part id Part_1"},
        {"mesh_missing", [](json& j, auto&) { j["parts"][1]["mesh"] = "parts/gone.obj"; }, "parts[1].mesh",
         "mesh file not found"},
        {"mesh_field", [](json& j, auto&) { j["parts"][2].erase("mesh"); }, "parts[2].mesh", "missing"},
        {"mesh_broken", [](json&, const fs::path& dir) { write_text(dir / "parts/base.ply", "ply\nformat ascii 1.0\nelement vertex 3\n"); },
         "parts[0].mesh", "parts/base.ply: line 3: unexpected end of file inside the header"},
        {"mesh_bad_index", [](json&, const fs::path& dir) { write_text(dir / "parts/cube.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n"); },
         "parts[1].mesh", "parts/cube.obj: line 4: vertex index out of range"},
        {"pose_length", [](json& j, auto&) { j["parts"][1]["initial_pose"] = {1, 2, 3}; }, "parts[1].initial_pose",
         "expected 6 numbers"},
        {"pose_type", [](json& j, auto&) { j["parts"][1]["initial_pose"] = "zero"; }, "parts[1].initial_pose",
         "expected an array of 6 numbers"},
        {"pose_value", [](json& j, auto&) { j["parts"][2]["final_pose"][3] = "abc"; }, "parts[2].final_pose[3]",
         "expected a finite number, got \"abc\""},
        {"pose_null", [](json& j, auto&) { j["parts"][2]["final_pose"][0] = nullptr; }, "parts[2].final_pose[0]",
         "expected a finite number, got null"},
        {"pose_absent", [](json& j, auto&) { j["parts"][1].erase("final_pose"); }, "parts[1].final_pose", "missing"},
        {"traj_type", [](json& j, auto&) { j["parts"][1]["trajectory"] = 3; }, "parts[1].trajectory",
         "expected an array of actions"},
        {"traj_action_length", [](json& j, auto&) { j["parts"][1]["trajectory"][0] = {1, 2}; }, "parts[1].trajectory[0]",
         "expected 6 numbers"},
        {"traj_value", [](json& j, auto&) { j["parts"][1]["trajectory"][1][2] = true; }, "parts[1].trajectory[1][2]",
         "expected a finite number, got true"},
        {"traj_sum", [](json& j, auto&) { j["parts"][2]["trajectory"][0][2] = -6.5; }, "parts[2].trajectory",
         "differs from final_pose [3, 3, 0, 0, 0, 0] in component 2 by 0.5"},
        {"base_moves", [](json& j, auto&) { j["parts"][0]["trajectory"] = {{0, 0, 1, 0, 0, 0}}; }, "parts[0].trajectory",
         "base part Part_0 never moves"},
        {"base_pose", [](json& j, auto&) { j["parts"][0]["final_pose"][5] = 0.1; }, "parts[0].final_pose[5]",
         "differs from initial_pose"},
        {"order_type", [](json& j, auto&) { j["order"] = "Part_1"; }, "order", "expected an array"},
        {"order_item", [](json& j, auto&) { j["order"][1] = 1; }, "order[1]", "expected a string"},
        {"order_unknown", [](json& j, auto&) { j["order"][0] = "Part_7"; }, "order[0]", "not the id of a part"},
        {"order_base", [](json& j, auto&) { j["order"].push_back("Part_0"); }, "order[2]", "base part"},
        {"order_twice", [](json& j, auto&) { j["order"][1] = "Part_2"; }, "order[1]", "listed twice"},
        {"order_missing", [](json& j, auto&) { j["order"].erase(1); }, "order", "Part_1 is missing"},
        {"images_type", [](json& j, auto&) { j["images"] = {1, 2}; }, "images", "expected an object"},
        {"images_value", [](json& j, auto&) { j["images"]["reference"] = 7; }, "images.reference", "expected a string"},
        {"overlap_type", [](json& j, auto&) { j["checks"] = {{"overlap_flag", "yes"}}; }, "checks.overlap_flag",
         "expected true or false"},
        {"not_object", [](json& j, auto&) { j = json::array(); }, "", "expected a JSON object"},
    };

    TempDir d;
    std::vector<Assembly> all = {good_assembly("good_1"), good_assembly("good_2")};
    for (const auto& c : cases) all.push_back(good_assembly(c.id));
    all.push_back(good_assembly("bad_json"));
    write_dataset(d.str(), all);
    for (const auto& c : cases) {
        const fs::path dir = d.path / c.id;
        json j = read_json(dir / "assembly.json");
        c.breakit(j, dir);
        write_json(dir / "assembly.json", j);
    }
    write_text(d.path / "bad_json/assembly.json", "{\n  \"format\": \"cadmate-assembly/1\",\n  \"id\": oops\n}\n");

    const Dataset ds = load_dataset(d.str());
    ASSERT_EQ(ds.assemblies.size(), 2u);
    EXPECT_EQ(ds.assemblies[0].id, "good_1");
    EXPECT_EQ(ds.assemblies[1].id, "good_2");
    EXPECT_EQ(ds.failed.size(), cases.size() + 1);
    for (const auto& c : cases) {
        const std::string msg = failure(ds, c.id);
        const std::string prefix = (d.path / c.id / "assembly.json").string() + ": " + (c.where.empty() ? "" : c.where + ": ");
        EXPECT_EQ(msg.rfind(prefix, 0), 0u) << c.id << ": expected the message to start with\n  " << prefix << "\ngot\n  " << msg;
        EXPECT_NE(msg.find(c.text), std::string::npos) << c.id << ": expected '" << c.text << "' in\n  " << msg;
    }
    const std::string js = failure(ds, "bad_json");
    EXPECT_NE(js.find("bad_json/assembly.json: line 3, column "), std::string::npos) << js;
    EXPECT_NE(js.find("invalid JSON"), std::string::npos) << js;
}

TEST(Dataset, BadManifestLinesAreRecordedAndTheRestLoads) {
    TempDir d;
    write_dataset(d.str(), {good_assembly("a"), good_assembly("b")});
    std::ifstream in(d.path / "manifest.jsonl");
    const std::string manifest((std::istreambuf_iterator<char>(in)), {});
    write_text(d.path / "manifest.jsonl",
               manifest + "\n{\"id\": 3, \"path\": \"a\"}\nnot json\n{\"id\": \"a\", \"path\": \"a\"}\n"
                          "{\"id\": \"c\"}\n{\"id\": \"ghost\", \"path\": \"ghost\"}\n");
    const Dataset ds = load_dataset(d.str());
    ASSERT_EQ(ds.assemblies.size(), 2u);
    EXPECT_NE(failure(ds, "manifest.jsonl:4").find("manifest.jsonl: line 4: \"id\" must be a non-empty string"),
              std::string::npos) << failure(ds, "manifest.jsonl:4");
    EXPECT_NE(failure(ds, "manifest.jsonl:5").find("line 5: invalid JSON"), std::string::npos);
    EXPECT_NE(failure(ds, "manifest.jsonl:6").find("duplicate id \"a\" (first listed on line 1)"), std::string::npos);
    EXPECT_NE(failure(ds, "manifest.jsonl:7").find("\"path\" must be a non-empty string"), std::string::npos);
    EXPECT_NE(failure(ds, "ghost").find("ghost/assembly.json: not found"), std::string::npos) << failure(ds, "ghost");
    EXPECT_EQ(ds.failed.size(), 5u);
}

TEST(Dataset, ManifestOrderVersusFolderScan) {
    TempDir d;
    write_dataset(d.str(), {good_assembly("zeta"), good_assembly("alpha"), good_assembly("mid")});
    // With the manifest: its order.
    {
        const Dataset ds = load_dataset(d.str());
        ASSERT_EQ(ds.assemblies.size(), 3u);
        EXPECT_EQ(ds.assemblies[0].id, "zeta");
        EXPECT_EQ(ds.assemblies[1].id, "alpha");
        EXPECT_EQ(ds.assemblies[2].id, "mid");
        EXPECT_EQ(ds.index.at("mid"), 2u);
    }
    // Without: every immediate sub-folder holding assembly.json, sorted by id; the id comes
    // from assembly.json, not the folder name.
    fs::remove(d.path / "manifest.jsonl");
    fs::create_directories(d.path / "not_an_assembly/parts");
    fs::rename(d.path / "mid", d.path / "aaa_folder");
    fs::copy(d.path / "alpha", d.path / "copy_of_alpha", fs::copy_options::recursive);
    const Dataset ds = load_dataset(d.str());
    ASSERT_EQ(ds.assemblies.size(), 3u);
    EXPECT_EQ(ds.assemblies[0].id, "alpha");
    EXPECT_EQ(ds.assemblies[1].id, "mid");
    EXPECT_EQ(ds.assemblies[1].dir, (d.path / "aaa_folder").string());
    EXPECT_EQ(ds.assemblies[2].id, "zeta");
    ASSERT_EQ(ds.failed.size(), 1u);
    EXPECT_NE(failure(ds, "copy_of_alpha").find("copy_of_alpha/assembly.json: id: duplicate assembly id \"alpha\" (also in folder alpha)"),
              std::string::npos) << failure(ds, "copy_of_alpha");
}

TEST(Dataset, ScanModeFailureIsKeyedByTheIdItDeclares) {
    TempDir d;
    write_dataset(d.str(), {good_assembly("one"), good_assembly("two")});
    fs::remove(d.path / "manifest.jsonl");
    json j = read_json(d.path / "two/assembly.json");
    j["base"] = "Part_5";
    write_json(d.path / "two/assembly.json", j);
    write_text(d.path / "one/assembly.json", "[");
    fs::rename(d.path / "one", d.path / "folder_one");
    const Dataset ds = load_dataset(d.str());
    EXPECT_TRUE(ds.assemblies.empty());
    EXPECT_NE(failure(ds, "two").find("base:"), std::string::npos);
    EXPECT_NE(failure(ds, "folder_one").find("invalid JSON"), std::string::npos) << failure(ds, "folder_one");
}

TEST(Dataset, WarningsNameTheFileAndTheAssemblyStillLoads) {
    TempDir d;
    Assembly open = good_assembly("open");
    auto holed = std::make_shared<Mesh>(*box(1, 1, 1));
    holed->triangles.pop_back();  // one missing triangle: 3 open edges
    open.parts[2].mesh_path = "parts/holed.ply";
    open.parts[2].mesh = holed;

    Assembly big = good_assembly("big");  // scaled by 2: side 20, not normalised
    for (auto& p : big.parts) {
        auto m = std::make_shared<Mesh>(*p.mesh);
        for (auto& v : m->vertices) v *= 2.0f;
        p.mesh = m;
        for (int k = 0; k < 3; ++k) p.initial_pose[k] *= 2, p.final_pose[k] *= 2;
        for (auto& a : p.trajectory)
            for (int k = 0; k < 3; ++k) a[k] *= 2;
    }
    big.parts[2].mesh = big.parts[1].mesh;

    Assembly off = good_assembly("off_centre");  // the whole assembly shifted by 1 in x
    for (auto& p : off.parts) p.initial_pose[0] += 1, p.final_pose[0] += 1;

    Assembly origin = good_assembly("origin");  // a mesh whose origin is not its box centre
    auto shifted = std::make_shared<Mesh>(*box(1, 1, 1));
    for (auto& v : shifted->vertices) v.z() += 0.01f;
    origin.parts[2].mesh_path = "parts/shifted.obj";
    origin.parts[2].mesh = shifted;

    Assembly degen = good_assembly("degenerate");
    TempDir tmp;
    write_dataset(d.str(), {open, big, off, origin, degen});
    // A degenerate face in the written OBJ (dropped on load, with a warning).
    std::ofstream(d.path / "degenerate/parts/cube.obj", std::ios::app) << "f 1 1 2\nf 2 3 3\n";

    const Dataset ds = load_dataset(d.str());
    EXPECT_TRUE(ds.failed.empty()) << (ds.failed.empty() ? "" : ds.failed.begin()->second);
    EXPECT_EQ(ds.assemblies.size(), 5u);
    const std::string w = dump_warnings(ds);
    EXPECT_TRUE(any_warning(ds, {(d.path / "open/parts/holed.ply").string() + ": mesh not closed: 3 open edges", "Part_2"})) << w;
    EXPECT_TRUE(any_warning(ds, {(d.path / "big/assembly.json").string() + ": dataset not normalised", "largest side is 20"})) << w;
    EXPECT_TRUE(any_warning(ds, {(d.path / "off_centre/assembly.json").string() + ": dataset not normalised", "centre is (1, 0, 0)"})) << w;
    EXPECT_TRUE(any_warning(ds, {(d.path / "origin/parts/shifted.obj").string() + ": mesh origin is not at its bounding-box centre"})) << w;
    EXPECT_TRUE(any_warning(ds, {(d.path / "degenerate/parts/cube.obj").string() + ": 2 degenerate triangles dropped"})) << w;
    EXPECT_EQ(ds.warnings.size(), 5u) << w;
    // The 1% tolerances: a 0.5% scale and a 0.5% shift are fine.
    TempDir d2;
    Assembly near = good_assembly("near");
    for (auto& p : near.parts) p.initial_pose[1] += 0.05, p.final_pose[1] += 0.05;
    write_dataset(d2.str(), {near});
    EXPECT_TRUE(load_dataset(d2.str()).warnings.empty());
}

TEST(Dataset, PoseToleranceIsAnOption) {
    TempDir d;
    Assembly a = good_assembly("tol");
    a.parts[2].trajectory[0][2] += 5e-7;  // within the default 1e-6
    write_dataset(d.str(), {a});
    EXPECT_EQ(load_dataset(d.str()).assemblies.size(), 1u);
    LoadOptions strict;
    strict.pose_tolerance = 1e-7;
    const Dataset ds = load_dataset(d.str(), strict);
    EXPECT_TRUE(ds.assemblies.empty());
    EXPECT_NE(failure(ds, "tol").find("parts[2].trajectory: "), std::string::npos) << failure(ds, "tol");
}

TEST(Dataset, WithoutMeshesStillChecksTheFilesExist) {
    TempDir d;
    write_dataset(d.str(), {good_assembly("a"), good_assembly("b")});
    fs::remove(d.path / "b/parts/base.ply");
    LoadOptions o;
    o.load_meshes = false;
    const Dataset ds = load_dataset(d.str(), o);
    ASSERT_EQ(ds.assemblies.size(), 1u);
    for (const auto& p : ds.assemblies[0].parts) EXPECT_FALSE(p.mesh);
    EXPECT_NE(failure(ds, "b").find("parts[0].mesh: mesh file not found"), std::string::npos);
}

TEST(Dataset, ExtraFieldsAreAcceptedAndOverlapFlagKept) {
    TempDir d;
    write_dataset(d.str(), {good_assembly("x")});
    json j = read_json(d.path / "x/assembly.json");
    j["notes"] = "anything";
    j["source"] = {{"repo", "r"}, {"normalisation", {{"scale", 2.5}}}};
    j["checks"] = {{"closed", true}, {"overlap_flag", true}, {"parts", {{"Part_0", {{"triangles", 12}}}}}};
    j["parts"][0]["source"] = "a + b";
    j["parts"][0]["source_body"] = "body";
    j.erase("images");
    j.erase("order");
    write_json(d.path / "x/assembly.json", j);
    const Dataset ds = load_dataset(d.str());
    ASSERT_EQ(ds.assemblies.size(), 1u) << (ds.failed.empty() ? "" : ds.failed.begin()->second);
    EXPECT_TRUE(ds.assemblies[0].overlap_flag);
    EXPECT_FALSE(ds.assemblies[0].has_order);
    EXPECT_TRUE(ds.assemblies[0].images.empty());
}

TEST(Dataset, ValidateInMemory) {
    std::vector<std::string> w;
    Assembly a = good_assembly("m");
    EXPECT_NO_THROW(validate_assembly(a, "m.json", w));
    EXPECT_TRUE(w.empty());
    a.parts[1].initial_pose[2] = std::nan("");
    try {
        validate_assembly(a, "m.json", w);
        ADD_FAILURE() << "expected DataError";
    } catch (const DataError& e) {
        EXPECT_EQ(e.file(), "m.json");
        EXPECT_EQ(e.where(), "parts[1].initial_pose[2]");
    }
}

TEST(Dataset, WriteRefusesWhatCannotLoad) {
    TempDir d;
    EXPECT_THROW(write_dataset(d.str(), {good_assembly("../escape")}), DataError);
    EXPECT_THROW(write_dataset(d.str(), {good_assembly("/abs")}), DataError);
    EXPECT_THROW(write_dataset(d.str(), {good_assembly("a//b")}), DataError);
    EXPECT_THROW(write_dataset(d.str(), {good_assembly("same"), good_assembly("same")}), DataError);
    Assembly bad = good_assembly("bad");
    bad.base = "Part_7";
    EXPECT_THROW(write_dataset(d.str(), {bad}), DataError);
    Assembly clash = good_assembly("clash");
    clash.parts[2].mesh = box(2, 1, 1);  // same file as Part_1, different mesh
    EXPECT_THROW(write_dataset(d.str(), {clash}), DataError);
}

TEST(Dataset, MissingRootThrows) {
    EXPECT_THROW(load_dataset("/nonexistent/cadmate/dataset"), DataError);
}

// ---- the real data (shared/data/real) -------------------------------------------------------

TEST(DatasetReal, AllAssembliesLoadAndMatchTheirChecks) {
    // Messages name files by the lexically normal path ("a/../b" -> "b").
    const fs::path root = fs::path(CADMATE_REAL_DATA_DIR).lexically_normal();
    if (!fs::is_directory(root)) GTEST_SKIP() << "real data folder " << root << " not found; skipping";
    const Dataset ds = load_dataset(root.string());
    for (const auto& [k, v] : ds.failed) ADD_FAILURE() << k << ": " << v;
    ASSERT_EQ(ds.assemblies.size(), 66u);

    // Manifest order, ids equal to paths.
    std::ifstream manifest(root / "manifest.jsonl");
    std::string line;
    size_t i = 0, parts = 0, flagged = 0;
    while (std::getline(manifest, line)) {
        if (line.empty()) continue;
        ASSERT_LT(i, ds.assemblies.size());
        EXPECT_EQ(ds.assemblies[i++].id, json::parse(line)["id"].get<std::string>());
    }
    EXPECT_EQ(i, 66u);

    std::set<std::string> open_assemblies;
    for (const Assembly& a : ds.assemblies) {
        parts += a.parts.size();
        flagged += a.overlap_flag;
        const json j = read_json(root / a.id / "assembly.json");
        EXPECT_EQ(a.overlap_flag, j["checks"]["overlap_flag"].get<bool>()) << a.id;
        for (const Part& p : a.parts) {
            const json& c = j["checks"]["parts"][p.id];
            ASSERT_TRUE(p.mesh) << a.id << " " << p.id;
            EXPECT_EQ(p.mesh->triangles.size(), c["triangles"].get<size_t>()) << a.id << " " << p.id;
            EXPECT_EQ(p.mesh->vertices.size(), c["vertices"].get<size_t>()) << a.id << " " << p.id;
            const MeshTopology t = mesh_topology(*p.mesh);
            const size_t open = c["open_edges"].get<size_t>();
            EXPECT_EQ(t.open_edges, open) << a.id << " " << p.id;
            if (open > 0) {
                open_assemblies.insert(a.id);
                EXPECT_TRUE(any_warning(ds, {(root / a.id / p.mesh_path).string() + ": mesh not closed: " +
                                                 std::to_string(open) + " open edges",
                                             p.id}))
                    << a.id << " " << p.id << "\n" << dump_warnings(ds);
            }
        }
    }
    EXPECT_EQ(parts, 199u);              // README: 199 parts
    EXPECT_EQ(flagged, 11u);             // README: 11 of 66 flagged
    EXPECT_EQ(open_assemblies.size(), 3u);  // README: 63 of 66 closed
    EXPECT_TRUE(open_assemblies.count("automate_isaacgymenvs/00117"));
    EXPECT_TRUE(any_warning(ds, {"automate_isaacgymenvs/00117/parts/Part_1.ply: mesh not closed: 50 open edges", "Part_1"}))
        << dump_warnings(ds);
    // The data is normalised and part-local (README): no such warnings.
    EXPECT_FALSE(any_warning(ds, {"not normalised"})) << dump_warnings(ds);
    EXPECT_FALSE(any_warning(ds, {"origin is not"})) << dump_warnings(ds);

    const Assembly* gt = ds.find("automate_isaacgymenvs/00117");
    ASSERT_NE(gt, nullptr);
    EXPECT_TRUE(gt->has_order);
    EXPECT_EQ(gt->order, std::vector<std::string>{"Part_0"});
    EXPECT_EQ(gt->base, "Part_1");
    EXPECT_EQ(gt->parts[0].trajectory.size(), 2u);
}

TEST(DatasetReal, OneSourceFolderLoadsByItsOwnManifest) {
    const fs::path root = fs::path(CADMATE_REAL_DATA_DIR) / "furniture_bench";
    if (!fs::is_directory(root)) GTEST_SKIP() << "real data folder " << root << " not found; skipping";
    LoadOptions o;
    o.load_meshes = false;
    const Dataset ds = load_dataset(root.string(), o);
    EXPECT_TRUE(ds.failed.empty()) << (ds.failed.empty() ? "" : ds.failed.begin()->first + ": " + ds.failed.begin()->second);
    EXPECT_EQ(ds.assemblies.size(), 8u);
}
