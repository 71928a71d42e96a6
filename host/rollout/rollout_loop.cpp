#include "rollout/rollout_loop.hpp"

#include <algorithm>
#include <chrono>

#include "model/common/model_error.hpp"
#include "model/tokenizer/normalize.hpp"
#include "rollout/turn_prompt.hpp"

namespace cadmate::rollout {
namespace {

constexpr const char* kEndOfAction = "<|end_of_action|>";

// Every sequence the loop opened, released however the loop ends.
struct Sequences {
    model::CausalLm& lm;
    std::vector<int> ids;
    int open() {
        ids.push_back(lm.new_sequence());
        return ids.back();
    }
    int fork(int seq) {
        ids.push_back(lm.fork(seq));
        return ids.back();
    }
    ~Sequences() {
        for (const int s : ids) lm.release(s);
    }
};

// The turn-end ids and strings, the generation options with them.
struct TurnEnds {
    int im_end = -1;
    int end_of_action = -1;  // when the tokenizer has it as one token
    model::GenerateOptions gen;
};

TurnEnds turn_ends(const model::BpeTokenizer& tok, const model::GenerateOptions& base) {
    TurnEnds e;
    e.gen = base;
    if (const auto id = tok.token_id("<|im_end|>")) e.im_end = *id;
    if (const auto id = tok.token_id(kEndOfAction)) e.end_of_action = *id;
    for (const int id : {e.im_end, e.end_of_action})
        if (id >= 0 && std::find(e.gen.stop_ids.begin(), e.gen.stop_ids.end(), id) == e.gen.stop_ids.end())
            e.gen.stop_ids.push_back(id);
    e.gen.stop_strings.push_back(kEndOfAction);
    return e;
}

// The assistant message of a generation and why it ended.
TurnRecord make_turn(const model::Generation& g, const model::BpeTokenizer& tok, const TurnEnds& ends) {
    TurnRecord t;
    t.ids = g.ids;
    t.logprobs = g.logprobs;
    std::vector<int> text_ids = g.ids;
    const int last = g.ids.empty() ? -1 : g.ids.back();
    if (g.finish == "stop_token") {
        if (last == ends.end_of_action) {
            t.finish = "end_of_action";  // part of the selection: stays in the text
        } else {
            t.finish = last == ends.im_end ? "im_end" : "stop_token";
            text_ids.pop_back();  // the end of the message, not text
        }
    } else {
        t.finish = g.finish;
    }
    // JSON needs valid UTF-8; the scorer parses exactly this text.
    t.text = model::utf8_lossy(tok.decode(text_ids));
    if (t.finish == "stop_string" && t.text.find(kEndOfAction) != std::string::npos) t.finish = "end_of_action";
    return t;
}

double seconds_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

model::SampleRng conversation_stream(std::uint64_t seed, const std::string& assembly_id, int sample) {
    std::uint64_t h = 1469598103934665603ull;  // FNV-1a
    for (const unsigned char c : assembly_id) h = (h ^ c) * 1099511628211ull;
    return model::SampleRng(seed ^ h, std::uint64_t(sample));
}

int default_max_turns(const Assembly& a) { return int(a.movable_count()) + 2; }

std::vector<Conversation> run_rollouts(model::CausalLm& lm, model::MessageEncoder& encoder,
                                       const model::BpeTokenizer& tokenizer,
                                       const std::vector<const Assembly*>& assemblies, const RolloutOptions& opt,
                                       RolloutStats* stats) {
    if (opt.samples < 1) throw model::ModelError("rollout: samples must be >= 1");
    if (opt.generate.max_new < 1) throw model::ModelError("rollout: max-new must be >= 1 (a turn needs a token)");
    if (opt.max_turns < 0) throw model::ModelError("rollout: max-turns must be >= 0");
    if (opt.views && !encoder.accepts_images())
        throw model::ModelError("rollout: vision mode needs a model that reads images");
    const auto t_start = std::chrono::steady_clock::now();
    const TurnEnds ends = turn_ends(tokenizer, opt.generate);
    const size_t K = size_t(opt.samples);

    std::vector<Conversation> convs;
    std::vector<model::SampleRng> rngs;
    convs.reserve(assemblies.size() * K);
    rngs.reserve(assemblies.size() * K);
    for (const Assembly* a : assemblies)
        for (size_t k = 0; k < K; ++k) {
            convs.emplace_back(*a, int(k), opt.max_turns > 0 ? opt.max_turns : default_max_turns(*a));
            rngs.push_back(conversation_stream(opt.seed, a->id, int(k)));
        }
    Sequences seqs{lm, {}};
    RolloutStats st;
    st.conversations = convs.size();

    // Turn 1: one prefill per assembly (all but its last token), forked into its samples;
    // the last token goes into each sample's continuation, whose logits start the turn.
    std::vector<model::Continuation> items;
    std::vector<size_t> item_conv;               // conversation of each item
    std::vector<std::vector<int>> item_inputs;  // what each item's turn records as its input
    size_t fed = 0;                              // tokens fed before this turn's generation
    auto t_turn = std::chrono::steady_clock::now();  // a turn's time includes feeding its inputs
    {
        std::vector<model::LmStep> steps;
        std::vector<std::vector<int>> prompts(assemblies.size());
        std::vector<int> base(assemblies.size(), -1);
        auto active = [&](size_t a) {
            for (size_t k = 0; k < K; ++k)
                if (!convs[a * K + k].done()) return true;
            return false;  // nothing to place, or --max-turns 0
        };
        if (opt.views) {  // every initial state drawn at once (in parallel where the views can)
            const auto t0 = std::chrono::steady_clock::now();
            std::vector<StateRequest> states;
            for (size_t a = 0; a < assemblies.size(); ++a)
                if (active(a)) states.push_back({assemblies[a], initial_poses(*assemblies[a])});
            opt.views->prefetch(states);
            st.inputs_s += seconds_since(t0);
        }
        for (size_t a = 0; a < assemblies.size(); ++a) {
            if (!active(a)) continue;
            base[a] = seqs.open();
            auto t0 = std::chrono::steady_clock::now();
            const model::Segments in = first_input(*assemblies[a], opt.views, opt.think);
            st.inputs_s += seconds_since(t0);
            t0 = std::chrono::steady_clock::now();
            prompts[a] = encoder.encode(base[a], in);
            st.encode_s += seconds_since(t0);
            if (prompts[a].empty()) throw model::ModelError("rollout: " + assemblies[a]->id + ": the first input has no tokens");
            for (size_t i = 0; i + 1 < prompts[a].size(); ++i) steps.push_back({base[a], prompts[a][i]});
        }
        const auto t0 = std::chrono::steady_clock::now();
        if (!steps.empty()) lm.forward(steps, {});
        st.model_s += seconds_since(t0);
        fed = steps.size();
        for (size_t a = 0; a < assemblies.size(); ++a) {
            if (base[a] < 0) continue;
            for (size_t k = 0; k < K; ++k) {
                const size_t i = a * K + k;
                if (convs[i].done()) continue;
                convs[i].seq = k == 0 ? base[a] : seqs.fork(base[a]);
                items.push_back({convs[i].seq, {prompts[a].back()}, &rngs[i]});
                item_conv.push_back(i);
                item_inputs.push_back(prompts[a]);
                ++fed;
            }
        }
    }

    for (int turn = 1; !items.empty(); ++turn) {
        auto t0 = std::chrono::steady_clock::now();
        const std::vector<model::Generation> gens = model::continue_many(lm, &tokenizer, items, ends.gen);
        st.model_s += seconds_since(t0);
        t0 = std::chrono::steady_clock::now();
        TurnProgress p;
        p.turn = turn;
        p.active = items.size();
        p.conversations = convs.size();
        p.input_tokens = fed;
        for (size_t j = 0; j < items.size(); ++j) {
            TurnRecord t = make_turn(gens[j], tokenizer, ends);
            t.input_ids = std::move(item_inputs[j]);
            p.new_tokens += t.ids.size();
            convs[item_conv[j]].add_turn(std::move(t));
        }
        st.engine_s += seconds_since(t0);
        p.seconds = seconds_since(t_turn);
        st.turns += p.active;
        st.new_tokens += p.new_tokens;
        st.input_tokens += p.input_tokens;
        if (opt.progress) opt.progress(p);
        t_turn = std::chrono::steady_clock::now();

        // The next user message goes onto the same sequence, after the turn's last id
        // (a generation never feeds its own final token).
        std::vector<model::Continuation> next;
        std::vector<size_t> next_conv;
        std::vector<std::vector<int>> next_inputs;
        fed = 0;
        if (opt.views) {  // the states every continuing conversation shows, drawn at once
            const auto t1 = std::chrono::steady_clock::now();
            std::vector<StateRequest> states;
            for (size_t j = 0; j < items.size(); ++j)
                if (const Conversation& c = convs[item_conv[j]]; !c.done()) states.push_back({&c.assembly(), c.poses()});
            opt.views->prefetch(states);
            st.inputs_s += seconds_since(t1);
        }
        for (size_t j = 0; j < items.size(); ++j) {
            const size_t i = item_conv[j];
            const Conversation& c = convs[i];
            if (c.done()) continue;
            const int last = c.turns().back().ids.back();
            auto t1 = std::chrono::steady_clock::now();
            const model::Segments in = next_input(c, opt.views, last != ends.im_end, opt.think);
            st.inputs_s += seconds_since(t1);
            t1 = std::chrono::steady_clock::now();
            std::vector<int> ids = encoder.encode(c.seq, in);
            st.encode_s += seconds_since(t1);
            std::vector<int> append{last};
            append.insert(append.end(), ids.begin(), ids.end());
            fed += append.size();
            next.push_back({c.seq, std::move(append), &rngs[i]});
            next_conv.push_back(i);
            next_inputs.push_back(std::move(ids));
        }
        items = std::move(next);
        item_conv = std::move(next_conv);
        item_inputs = std::move(next_inputs);
    }
    st.seconds = seconds_since(t_start);
    if (stats) *stats = st;
    return convs;
}

}  // namespace cadmate::rollout
