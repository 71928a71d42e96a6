#include "model/checkpoint/checkpoint.hpp"

#include <nlohmann/json.hpp>

#include <set>

#include "model/checkpoint/read_text.hpp"
#include "model/common/model_error.hpp"

namespace cadmate::model {

namespace {

std::string shape_str(const std::vector<std::int64_t>& s) {
    std::string out = "[";
    for (std::size_t i = 0; i < s.size(); ++i) out += (i ? ", " : "") + std::to_string(s[i]);
    return out + "]";
}

}  // namespace

Checkpoint::Checkpoint(const std::string& dir) : Checkpoint(dir, load_qwen3_config(dir + "/config.json")) {}

Checkpoint::Checkpoint(const std::string& dir, Qwen3Config config) : dir_(dir), config_(std::move(config)) {
    const std::string single = dir + "/model.safetensors";
    const std::string index = dir + "/model.safetensors.index.json";
    if (file_exists(single)) {
        shards_.push_back(std::make_unique<SafetensorsFile>(single));
    } else if (file_exists(index)) {
        const nlohmann::json j = nlohmann::json::parse(read_text_file(index), nullptr, false);
        if (j.is_discarded() || !j.is_object() || !j.contains("weight_map") || !j["weight_map"].is_object())
            throw ModelError(index + ": want a JSON object with a 'weight_map' object");
        std::map<std::string, std::string> wanted;  // tensor -> shard file name
        std::set<std::string> files;
        for (auto it = j["weight_map"].begin(); it != j["weight_map"].end(); ++it) {
            if (!it.value().is_string()) throw ModelError(index + ": weight_map '" + it.key() + "' is not a string");
            const std::string f = it.value().get<std::string>();
            // Shards live beside the index: a path that leaves the directory is refused.
            if (f.empty() || f.find('/') != std::string::npos || f == "." || f == "..")
                throw ModelError(index + ": weight_map '" + it.key() + "' names a bad shard file '" + f + "'");
            wanted[it.key()] = f;
            files.insert(f);
        }
        std::map<std::string, const SafetensorsFile*> by_name;
        for (const auto& f : files) {
            shards_.push_back(std::make_unique<SafetensorsFile>(dir + "/" + f));
            by_name[f] = shards_.back().get();
        }
        for (const auto& [t, f] : wanted)
            if (!by_name[f]->index().tensors.count(t))
                throw ModelError(dir + "/" + f + ": tensor '" + t + "' listed in the index is missing");
    } else {
        throw ModelError(dir + ": no model.safetensors or model.safetensors.index.json");
    }
    for (const auto& s : shards_)
        for (const auto& [name, view] : s->index().tensors) {
            if (tensors_.count(name))
                throw ModelError(s->path() + ": tensor '" + name + "' also in " + file_of_[name]);
            tensors_[name] = &view;
            file_of_[name] = s->path();
        }
}

const TensorView& Checkpoint::tensor(const std::string& name) const {
    const auto it = tensors_.find(name);
    if (it == tensors_.end()) throw ModelError(dir_ + ": checkpoint has no tensor '" + name + "'");
    return *it->second;
}

std::vector<float> Checkpoint::load_f32(const std::string& name, const std::vector<std::int64_t>& shape) const {
    const TensorView& t = tensor(name);
    const std::string& file = file_of_.at(name);
    if (t.shape != shape)
        throw ModelError(file + ": tensor '" + name + "' has shape " + shape_str(t.shape) + ", want " +
                         shape_str(shape));
    if (!dtype_is_loadable(t.dtype))
        throw ModelError(file + ": tensor '" + name + "' has dtype " + std::string(dtype_name(t.dtype)) +
                         " (want F32, F16 or BF16)");
    std::vector<float> out(t.numel);
    convert_to_f32(t.dtype, t.data.data(), t.numel, out.data());
    return out;
}

std::vector<std::string> Checkpoint::names() const {
    std::vector<std::string> out;
    for (const auto& [n, _] : tensors_) out.push_back(n);
    return out;
}

}  // namespace cadmate::model
