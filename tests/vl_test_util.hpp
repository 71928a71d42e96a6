// The tiny Qwen3-VL fixture (tests/fixtures/qwen3vl-tiny, scripts/make_qwen3vl_fixture.py):
// its directory, golden.json's arrays and grids, and its vision outputs as ImageFeatures.
#pragma once

#include <gtest/gtest.h>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <string>
#include <utility>
#include <vector>

#include "gpu_test_util.hpp"
#include "model/vl/qwen3vl_cpu.hpp"
#include "model_test_util.hpp"

namespace cadmate::vl_test {

inline std::string fixture_dir() { return model_test::source_path("tests/fixtures/qwen3vl-tiny"); }

// A JSON array of rows, flattened.
inline std::vector<float> floats2d(const nlohmann::json& a) {
    std::vector<float> out;
    for (const auto& row : a)
        for (const auto& x : row) out.push_back(x.get<float>());
    return out;
}

// An image entry's "grid_thw".
inline model::GridThw grid_of(const nlohmann::json& im) {
    const auto g = im.at("grid_thw").get<std::vector<int>>();
    return {g.at(0), g.at(1), g.at(2)};
}

// Checks an encoder's output for one golden image entry (one image of grid g): its token
// count, width 64 (the fixture's), merged embeddings and DeepStack features within 1e-4 of
// transformers'. Returns the largest differences {embeddings, DeepStack}.
inline std::pair<double, double> expect_golden_features(const model::VisionOutput& out, const nlohmann::json& im,
                                                        const model::GridThw& g) {
    EXPECT_EQ(out.tokens_per_image, (std::vector<int>{static_cast<int>(g.patches() / 4)}));
    EXPECT_EQ(out.out_hidden, 64);
    const double de = test::max_abs_diff(out.embeds, floats2d(im["embeds"]));
    EXPECT_LT(de, 1e-4) << im["file"];
    EXPECT_EQ(out.deepstack.size(), im["deepstack"].size());
    double dd = 0;
    for (std::size_t k = 0; k < std::min(out.deepstack.size(), im["deepstack"].size()); ++k)
        dd = std::max(dd, test::max_abs_diff(out.deepstack[k], floats2d(im["deepstack"][k])));
    EXPECT_LT(dd, 1e-4) << im["file"];
    return {de, dd};
}

// golden.json's images[i]: grid, merged embeddings and DeepStack features.
inline std::vector<model::ImageFeatures> golden_images(const nlohmann::json& g) {
    std::vector<model::ImageFeatures> out;
    for (const auto& im : g["images"]) {
        model::ImageFeatures f;
        const auto thw = im["grid_thw"].get<std::vector<int>>();
        f.grid = {thw.at(0), thw.at(1), thw.at(2)};
        f.embeds = floats2d(im["embeds"]);
        for (const auto& d : im["deepstack"]) f.deepstack.push_back(floats2d(d));
        out.push_back(std::move(f));
    }
    return out;
}

}  // namespace cadmate::vl_test
