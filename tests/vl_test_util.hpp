// The tiny Qwen3-VL fixture (tests/fixtures/qwen3vl-tiny, scripts/make_qwen3vl_fixture.py):
// its directory, golden.json's arrays and grids, and its vision outputs as ImageFeatures.
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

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
