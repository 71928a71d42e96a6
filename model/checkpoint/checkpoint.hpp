// A Hugging Face checkpoint directory: config.json plus model.safetensors, or the shards
// named by model.safetensors.index.json. Shards stay mapped; tensors are looked up by name.
#pragma once

#include <map>
#include <memory>
#include <string>
#include <vector>

#include "model/checkpoint/qwen3_config.hpp"
#include "model/checkpoint/safetensors.hpp"

namespace cadmate::model {

class Checkpoint {
public:
    explicit Checkpoint(const std::string& dir);
    // The tensors of `dir` with a config parsed elsewhere (a Qwen3-VL config's text_config).
    Checkpoint(const std::string& dir, Qwen3Config config);

    const Qwen3Config& config() const { return config_; }
    const std::string& dir() const { return dir_; }
    bool has(const std::string& name) const { return tensors_.count(name) != 0; }
    const TensorView& tensor(const std::string& name) const;  // throws naming the tensor
    // The tensor as fp32, after checking its shape is exactly `shape`.
    std::vector<float> load_f32(const std::string& name, const std::vector<std::int64_t>& shape) const;
    std::vector<std::string> names() const;

private:
    std::string dir_;
    Qwen3Config config_;
    std::vector<std::unique_ptr<SafetensorsFile>> shards_;
    std::map<std::string, const TensorView*> tensors_;
    std::map<std::string, std::string> file_of_;  // tensor -> shard path, for messages
};

}  // namespace cadmate::model
