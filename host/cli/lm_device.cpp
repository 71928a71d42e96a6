#include "cli/lm_device.hpp"

#include <stdexcept>

#include "device/device_select.hpp"
#include "model/checkpoint/checkpoint.hpp"
#include "model/qwen3/weights.hpp"

#if CADMATE_HAVE_CUDA
#include "kernels/model/qwen3_gpu.hpp"
#include "kernels/model/qwen3vl_gpu_backend.hpp"
#endif

namespace cadmate::cli {

namespace {

void check_dtype(const std::string& dtype_flag) {
    if (dtype_flag != "auto" && dtype_flag != "fp32" && dtype_flag != "bf16")
        throw std::invalid_argument("--dtype must be auto, fp32 or bf16, not '" + dtype_flag + "'");
}

void check_random(const RandomWeights& random, const DeviceChoice& dev) {
    if (random && dev.device == Device::Cpu)
        throw std::invalid_argument("--random-weights needs the CUDA forward (--device cuda); the CPU forward loads "
                                    "the checkpoint's weights");
}

}  // namespace

LoadedVlLm load_vl_lm(const std::string& dir, const std::string& device_flag, const std::string& dtype_flag,
                      RandomWeights random) {
    check_dtype(dtype_flag);
    const DeviceChoice dev = select_device(device_flag);
    check_random(random, dev);
    LoadedVlLm out;
    out.config = model::load_qwen3vl_config(dir + "/config.json");
    if (dev.device == Device::Cpu) {
        out.cpu = std::make_unique<model::Qwen3VLCpu>(dir, out.config);
        out.backend = std::make_unique<model::Qwen3CpuVlBackend>(out.cpu->text());
        out.lm = std::make_unique<model::Qwen3VLLm>(out.config, *out.backend);
        out.detail = "cpu (fp32, Qwen3-VL)";
        return out;
    }
#if CADMATE_HAVE_CUDA
    // auto: fp32 when the checkpoint's embedding is stored in fp32 (the golden fixtures), else
    // bf16 (random weights too: the precision a real checkpoint's speed is measured in).
    bool fp32 = dtype_flag == "fp32";
    if (!random && dtype_flag == "auto") {
        const model::Checkpoint ckpt(dir, out.config.text);
        fp32 = ckpt.tensor(model::qwen3vl_text_prefix(ckpt) + "embed_tokens.weight").dtype == model::DType::F32;
    }
    gpu::Qwen3GpuOptions opt;
    opt.dtype = fp32 ? gpu::LmType::f32 : gpu::LmType::bf16;
    std::unique_ptr<gpu::Qwen3Gpu> text =
        random ? gpu::Qwen3Gpu::random(out.config.text, opt, *random)
               : std::make_unique<gpu::Qwen3Gpu>(model::load_qwen3vl_text_weights(dir, out.config), opt);
    out.backend = std::make_unique<gpu::Qwen3GpuVlBackend>(*text);
    out.gpu_text = std::move(text);
    out.lm = std::make_unique<model::Qwen3VLLm>(out.config, *out.backend);
    out.detail = dev.detail + (fp32 ? ", fp32, Qwen3-VL" : ", bf16, Qwen3-VL") + (random ? ", random weights" : "");
    out.cuda = true;
    out.fp32 = fp32;
    return out;
#else
    throw DeviceUnavailable("--device cuda: this build has no CUDA kernels");
#endif
}

LoadedLm load_lm(const std::string& dir, const std::string& device_flag, const std::string& dtype_flag,
                 RandomWeights random) {
    check_dtype(dtype_flag);
    const DeviceChoice dev = select_device(device_flag);
    check_random(random, dev);
    LoadedLm out;
#if CADMATE_HAVE_CUDA
    if (random) {
        gpu::Qwen3GpuOptions opt;
        opt.dtype = dtype_flag == "fp32" ? gpu::LmType::f32 : gpu::LmType::bf16;
        out.lm = gpu::Qwen3Gpu::random(model::load_qwen3_config(dir + "/config.json"), opt, *random);
        out.detail = dev.detail + (dtype_flag == "fp32" ? ", fp32" : ", bf16") + ", random weights";
        return out;
    }
#endif
    const model::Checkpoint ckpt(dir);
    if (dev.device == Device::Cpu) {
        out.cpu = std::make_unique<model::Qwen3Cpu>(model::load_qwen3_weights(ckpt));
        out.lm = std::make_unique<model::Qwen3CpuLm>(*out.cpu);
        out.detail = "cpu (fp32)";
        return out;
    }
#if CADMATE_HAVE_CUDA
    bool fp32 = dtype_flag == "fp32";
    if (dtype_flag == "auto") fp32 = ckpt.tensor("model.embed_tokens.weight").dtype == model::DType::F32;
    gpu::Qwen3GpuOptions opt;
    opt.dtype = fp32 ? gpu::LmType::f32 : gpu::LmType::bf16;
    out.lm = std::make_unique<gpu::Qwen3Gpu>(model::load_qwen3_weights(ckpt), opt);
    out.detail = dev.detail + (fp32 ? ", fp32" : ", bf16");
    return out;
#else
    throw DeviceUnavailable("--device cuda: this build has no CUDA kernels");
#endif
}

}  // namespace cadmate::cli
