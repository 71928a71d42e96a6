// Opens a Qwen3 checkpoint on the device `--device` names (SPEC 11: auto = a GPU when one is
// present): the CPU forward, or the CUDA one with `--dtype` weights (auto: fp32 when the
// checkpoint's embedding is stored in fp32, else bf16).
#pragma once

#include <cstdint>
#include <memory>
#include <optional>
#include <string>

#include "model/qwen3/causal_lm.hpp"
#include "model/vl/qwen3vl_lm.hpp"

namespace cadmate::cli {

struct LoadedLm {
    std::unique_ptr<model::Qwen3Cpu> cpu;   // the CPU forward (when it runs)
    std::unique_ptr<model::CausalLm> lm;    // what generation calls
    std::string detail;                     // "cpu" or "cuda:0 (...), bf16"
};

// Random weights instead of the checkpoint's (`--random-weights SEED`): only config.json is
// read and the CUDA forward fills every tensor of that shape with seeded uniform noise, for
// speed measurements at a real model's shape without its 10 GB of weights (speed does not
// depend on the values). The CPU forward always loads weights: a seed with it is an error.
using RandomWeights = std::optional<std::uint64_t>;

// Throws DeviceUnavailable / std::invalid_argument for a bad flag, ModelError for a bad checkpoint.
LoadedLm load_lm(const std::string& dir, const std::string& device_flag, const std::string& dtype_flag,
                 RandomWeights random = std::nullopt);

// A Qwen3-VL checkpoint's language side on that device: the CPU decoder, or the CUDA one
// (same --dtype rule), behind the device-agnostic Qwen3VLLm (images queued to it).
struct LoadedVlLm {
    model::Qwen3VLConfig config;
    std::unique_ptr<model::CausalLm> gpu_text;         // the CUDA decoder (when it runs); destroyed last
    std::unique_ptr<model::Qwen3VLCpu> cpu;            // the CPU decoder (when it runs)
    std::unique_ptr<model::VlTextBackend> backend;
    std::unique_ptr<model::Qwen3VLLm> lm;              // what generation calls
    std::string detail;
    bool cuda = false, fp32 = true;  // where the decoder runs, in which precision
};
LoadedVlLm load_vl_lm(const std::string& dir, const std::string& device_flag, const std::string& dtype_flag,
                      RandomWeights random = std::nullopt);

}  // namespace cadmate::cli
