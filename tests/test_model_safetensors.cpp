// Safetensors parsing and checkpoint loading: values of every float dtype against
// hand-computed bit patterns, and every corrupt-header case a clear error naming the tensor.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>

#include "model/checkpoint/checkpoint.hpp"
#include "model/checkpoint/dtype.hpp"
#include "model/checkpoint/safetensors.hpp"
#include "model/common/model_error.hpp"
#include "model_test_util.hpp"

using namespace cadmate::model;
using cadmate::model_test::safetensors_bytes;

namespace {

// Expects parse_safetensors to throw a ModelError whose message contains every fragment.
void expect_error(const std::string& bytes, std::initializer_list<const char*> fragments) {
    try {
        parse_safetensors(bytes, "bad.safetensors");
        FAIL() << "no error";
    } catch (const ModelError& e) {
        const std::string msg = e.what();
        EXPECT_NE(msg.find("bad.safetensors"), std::string::npos) << msg;
        for (const char* f : fragments) EXPECT_NE(msg.find(f), std::string::npos) << "want '" << f << "' in: " << msg;
    }
}

}  // namespace

TEST(ModelDType, HalfAndBfloatBitPatterns) {
    EXPECT_EQ(f16_to_f32(0x3C00), 1.0f);
    EXPECT_EQ(f16_to_f32(0xC000), -2.0f);
    EXPECT_EQ(f16_to_f32(0x7BFF), 65504.0f);
    EXPECT_EQ(f16_to_f32(0x0001), std::ldexp(1.0f, -24));  // smallest subnormal
    EXPECT_EQ(f16_to_f32(0x3555), 0.333251953125f);
    EXPECT_TRUE(std::isinf(f16_to_f32(0x7C00)));
    EXPECT_TRUE(std::isnan(f16_to_f32(0x7E00)));
    EXPECT_EQ(bf16_to_f32(0x3F80), 1.0f);
    EXPECT_EQ(bf16_to_f32(0xC0A0), -5.0f);
    EXPECT_EQ(f32_to_bf16(1.0f), 0x3F80);
    EXPECT_EQ(f32_to_bf16(1.00390625f), 0x3F80);  // halfway 1 + 2^-8: ties to even (down)
    EXPECT_EQ(f32_to_bf16(1.01171875f), 0x3F82);  // halfway 1 + 3*2^-8: ties to even (up)
}

TEST(ModelSafetensors, ParsesAllFloatDtypes) {
    // F32 [2] = {1.5, -2}; F16 [1,2] = {1, -2}; BF16 [2] = {1, -5}; metadata passes through.
    const std::string data = cadmate::model_test::floats_bytes({1.5f, -2.0f}) + std::string("\x00\x3C\x00\xC0", 4) +
                             std::string("\x80\x3F\xA0\xC0", 4);
    const std::string header =
        R"({"a":{"dtype":"F32","shape":[2],"data_offsets":[0,8]},)"
        R"("b":{"dtype":"F16","shape":[1,2],"data_offsets":[8,12]},)"
        R"("c":{"dtype":"BF16","shape":[2],"data_offsets":[12,16]},"__metadata__":{"format":"pt"}})";
    const auto idx = parse_safetensors(safetensors_bytes(header, data), "ok");
    ASSERT_EQ(idx.tensors.size(), 3u);
    EXPECT_EQ(idx.metadata.at("format"), "pt");
    const auto& b = idx.tensors.at("b");
    EXPECT_EQ(b.shape, (std::vector<std::int64_t>{1, 2}));
    EXPECT_EQ(b.numel, 2u);
    float out[2];
    convert_to_f32(DType::F32, idx.tensors.at("a").data.data(), 2, out);
    EXPECT_EQ(out[0], 1.5f);
    EXPECT_EQ(out[1], -2.0f);
    convert_to_f32(DType::F16, b.data.data(), 2, out);
    EXPECT_EQ(out[0], 1.0f);
    EXPECT_EQ(out[1], -2.0f);
    convert_to_f32(DType::BF16, idx.tensors.at("c").data.data(), 2, out);
    EXPECT_EQ(out[0], 1.0f);
    EXPECT_EQ(out[1], -5.0f);
}

TEST(ModelSafetensors, ScalarsAndEmptyTensors) {
    const std::string header = R"({"s":{"dtype":"F32","shape":[],"data_offsets":[0,4]},)"
                               R"("e":{"dtype":"F32","shape":[0,3],"data_offsets":[4,4]}})";
    const auto idx = parse_safetensors(safetensors_bytes(header, std::string(4, '\0')), "ok");
    EXPECT_EQ(idx.tensors.at("s").numel, 1u);
    EXPECT_EQ(idx.tensors.at("e").numel, 0u);
}

TEST(ModelSafetensors, CorruptHeadersAreClearErrors) {
    const std::string d8(8, '\0');
    expect_error("short", {"shorter than the 8-byte"});
    std::string huge(8, '\xff');
    expect_error(huge + "{}", {"exceeds the 100 MiB limit"});
    std::string past = safetensors_bytes("{}", "");
    past[0] = 50;  // claims 50 header bytes, has 2
    expect_error(past, {"past the end of the file"});
    expect_error(safetensors_bytes("{not json", d8), {"not valid JSON"});
    expect_error(safetensors_bytes("[1,2]", d8), {"not a JSON object"});
    expect_error(safetensors_bytes(R"({"w":{"shape":[2],"data_offsets":[0,8]}})", d8), {"'w'", "missing 'dtype'"});
    expect_error(safetensors_bytes(R"({"w":{"dtype":"Q4","shape":[2],"data_offsets":[0,8]}})", d8),
                 {"'w'", "unknown dtype 'Q4'"});
    expect_error(safetensors_bytes(R"({"w":{"dtype":"F32","shape":[-2],"data_offsets":[0,8]}})", d8),
                 {"'w'", "shape entry"});
    expect_error(safetensors_bytes(R"({"w":{"dtype":"F32","shape":[2.5],"data_offsets":[0,8]}})", d8),
                 {"'w'", "shape entry"});
    expect_error(safetensors_bytes(R"({"w":{"dtype":"F32","shape":[2],"data_offsets":[0,16]}})", d8),
                 {"'w'", "past the data section"});
    expect_error(safetensors_bytes(R"({"w":{"dtype":"F32","shape":[3],"data_offsets":[0,8]}})", d8),
                 {"'w'", "needs 12"});
    expect_error(safetensors_bytes(R"({"w":{"dtype":"F32","shape":[1],"data_offsets":[8,4]}})", d8),
                 {"'w'", "begin > end"});
    expect_error(safetensors_bytes(R"({"w":{"dtype":"F32","shape":[2],"data_offsets":[0]}})", d8),
                 {"'w'", "[begin, end]"});
    expect_error(safetensors_bytes(R"({"w":{"dtype":"F32","shape":[2],"data_offsets":[0,8],"x":1}})", d8),
                 {"'w'", "unexpected fields"});
    // 2^32 * 2^32 elements overflow 64 bits; 2^31 * 2^31 elements fit, but not their 2^64 bytes.
    expect_error(safetensors_bytes(R"({"w":{"dtype":"F32","shape":[4294967296,4294967296],"data_offsets":[0,8]}})", d8),
                 {"'w'", "overflows"});
    expect_error(safetensors_bytes(R"({"w":{"dtype":"F32","shape":[2147483648,2147483648],"data_offsets":[0,8]}})", d8),
                 {"'w'", "overflows"});
    expect_error(safetensors_bytes(R"({"a":{"dtype":"F32","shape":[2],"data_offsets":[0,8]},)"
                                   R"("b":{"dtype":"F32","shape":[1],"data_offsets":[4,8]}})",
                                   d8),
                 {"'a'", "'b'", "overlap"});
    expect_error(safetensors_bytes(R"({"__metadata__":{"k":3}})", d8), {"__metadata__ 'k'"});
}

TEST(ModelSafetensors, FileErrorsNameThePath) {
    try {
        SafetensorsFile f("/nonexistent/model.safetensors");
        FAIL();
    } catch (const ModelError& e) {
        EXPECT_NE(std::string(e.what()).find("/nonexistent/model.safetensors"), std::string::npos);
    }
}

namespace {
const char* kTinyConfig = R"({"architectures":["Qwen3ForCausalLM"],"model_type":"qwen3","hidden_size":2,
 "intermediate_size":4,"num_hidden_layers":0,"num_attention_heads":1,"num_key_value_heads":1,"head_dim":2,
 "vocab_size":3,"tie_word_embeddings":false,"rms_norm_eps":1e-6,"rope_theta":10000.0,"eos_token_id":[2,1]})";
}

TEST(ModelCheckpoint, ShardedIndexAndBadShardNames) {
    // num_hidden_layers must be positive: a zero is a config error naming the field.
    const auto dir = cadmate::model_test::temp_dir("ckpt");
    cadmate::model_test::write_file(dir / "config.json", kTinyConfig);
    try {
        Checkpoint c(dir.string());
        FAIL();
    } catch (const ModelError& e) {
        EXPECT_NE(std::string(e.what()).find("num_hidden_layers"), std::string::npos) << e.what();
    }
    std::string cfg = kTinyConfig;
    cfg.replace(cfg.find("\"num_hidden_layers\":0"), 21, "\"num_hidden_layers\":1");
    cadmate::model_test::write_file(dir / "config.json", cfg);
    EXPECT_THROW(Checkpoint(dir.string()), ModelError);  // no weights at all
    cadmate::model_test::write_file(dir / "model.safetensors.index.json", R"({"weight_map":{"x":"../evil.safetensors"}})");
    try {
        Checkpoint c(dir.string());
        FAIL();
    } catch (const ModelError& e) {
        EXPECT_NE(std::string(e.what()).find("bad shard file"), std::string::npos) << e.what();
    }
    // Two shards; the index lists a tensor the shard lacks.
    cadmate::model_test::write_file(
        dir / "a.safetensors",
        safetensors_bytes(R"({"x":{"dtype":"F32","shape":[2],"data_offsets":[0,8]}})", cadmate::model_test::floats_bytes({1, 2})));
    cadmate::model_test::write_file(
        dir / "b.safetensors",
        safetensors_bytes(R"({"y":{"dtype":"BF16","shape":[1,2],"data_offsets":[0,4]}})", std::string("\x80\x3F\x00\x40", 4)));
    cadmate::model_test::write_file(dir / "model.safetensors.index.json",
                                    R"({"weight_map":{"x":"a.safetensors","y":"b.safetensors","z":"b.safetensors"}})");
    try {
        Checkpoint c(dir.string());
        FAIL();
    } catch (const ModelError& e) {
        EXPECT_NE(std::string(e.what()).find("'z'"), std::string::npos) << e.what();
    }
    cadmate::model_test::write_file(dir / "model.safetensors.index.json",
                                    R"({"weight_map":{"x":"a.safetensors","y":"b.safetensors"}})");
    const Checkpoint c(dir.string());
    EXPECT_EQ(c.config().eos_token_ids, (std::vector<int>{2, 1}));
    EXPECT_EQ(c.load_f32("y", {1, 2}), (std::vector<float>{1.0f, 2.0f}));
    EXPECT_EQ(c.load_f32("x", {2}), (std::vector<float>{1.0f, 2.0f}));
    try {
        c.load_f32("x", {1, 2});
        FAIL();
    } catch (const ModelError& e) {
        EXPECT_NE(std::string(e.what()).find("a.safetensors: tensor 'x' has shape [2], want [1, 2]"), std::string::npos)
            << e.what();
    }
    std::filesystem::remove_all(dir);
}

TEST(ModelCheckpoint, ConfigValidation) {
    EXPECT_THROW(parse_qwen3_config("[]", "c.json"), ModelError);
    std::string cfg = kTinyConfig;
    cfg.replace(cfg.find("\"num_key_value_heads\":1"), 23, "\"num_key_value_heads\":3");
    EXPECT_THROW(parse_qwen3_config(cfg, "c.json"), ModelError);  // heads not a multiple of kv heads
    std::string no_hd = kTinyConfig;
    no_hd.replace(no_hd.find("\"head_dim\":2,"), 13, "");
    no_hd.replace(no_hd.find("\"num_hidden_layers\":0"), 21, "\"num_hidden_layers\":1");
    EXPECT_EQ(parse_qwen3_config(no_hd, "c.json").head_dim, 2);  // hidden / heads
    // More heads than hidden units and no head_dim: the default hidden / heads is 0, which
    // passes "even" but is no shape at all.
    std::string zero_hd = no_hd;
    zero_hd.replace(zero_hd.find("\"num_attention_heads\":1"), 23, "\"num_attention_heads\":4");
    EXPECT_THROW(parse_qwen3_config(zero_hd, "c.json"), ModelError);
    std::string scaled = no_hd;
    scaled.replace(scaled.size() - 1, 1, R"(,"rope_scaling":{"rope_type":"yarn","factor":4}})");
    EXPECT_THROW(parse_qwen3_config(scaled, "c.json"), ModelError);
    // transformers 5 layout: rope_theta inside rope_parameters.
    std::string v5 = no_hd;
    v5.replace(v5.find("\"rope_theta\":10000.0"), 20, R"("rope_parameters":{"rope_theta":500.0,"rope_type":"default"})");
    EXPECT_EQ(parse_qwen3_config(v5, "c.json").rope_theta, 500.0);
    std::string v5y = v5;
    v5y.replace(v5y.find("\"default\""), 9, "\"yarn\"");
    EXPECT_THROW(parse_qwen3_config(v5y, "c.json"), ModelError);
}
