// RenderedViews::prefetch (rollout vision mode): a turn's distinct states drawn on several
// threads, one OSMesa context each, give the same bytes as drawing them one by one on one
// context, and views() then answers from what was drawn.
#if CADMATE_HAVE_RENDER

#include <gtest/gtest.h>

#include <vector>

#include "rollout/rendered_views.hpp"
#include "test_assemblies.hpp"

namespace cadmate {
namespace {

RenderOptions small_views() {
    RenderOptions ro;
    ro.size = 64;
    ro.supersample = 2;
    return ro;
}

// Eight states of the peg: the initial one and the peg lifted, shifted and turned.
std::vector<std::vector<Pose>> peg_states(const Assembly& peg) {
    std::vector<std::vector<Pose>> out;
    for (int k = 0; k < 8; ++k)
        out.push_back({peg.parts[0].initial_pose,
                       k == 0 ? peg.parts[1].initial_pose : Pose{0.3 * k, -0.2 * k, 4.0 - 0.5 * k, 0, 0.1 * k, 0.2 * k}});
    return out;
}

TEST(RenderedViews, PrefetchOnThreadsDrawsTheBytesOfOneByOne) {
    const Assembly peg = test_assemblies::peg_on_slab();
    const auto states = peg_states(peg);
    rollout::RenderedViews serial(small_views(), 1);
    rollout::RenderedViews parallel(small_views(), 4);
    std::vector<rollout::StateRequest> requests;
    for (const auto& s : states) requests.push_back({&peg, s});
    requests.push_back({&peg, states[3]});  // a state two conversations share is drawn once
    parallel.prefetch(requests);
    EXPECT_EQ(parallel.states_drawn(), states.size());  // once each, the shared one too
    for (size_t k = 0; k < states.size(); ++k) {
        const model::StateImages want = serial.views(peg, states[k]);
        const model::StateImages got = parallel.views(peg, states[k]);
        for (size_t v = 0; v < 3; ++v) {
            ASSERT_EQ(got[v]->width, 64);
            EXPECT_EQ(got[v]->rgb, want[v]->rgb) << "state " << k << " view " << v;
        }
        // Answered from the prefetch: the same image objects, not a second drawing.
        EXPECT_EQ(parallel.views(peg, states[k])[0].get(), got[0].get());
    }
    EXPECT_EQ(parallel.states_drawn(), states.size());
    // Distinct states give distinct images (the comparison above is not vacuous).
    EXPECT_NE(serial.views(peg, states[0])[0]->rgb, serial.views(peg, states[5])[0]->rgb);
}

TEST(RenderedViews, APrefetchKeepsTheStatesItWasGivenAndDrawsOnlyNewOnes) {
    const Assembly peg = test_assemblies::peg_on_slab();
    const auto states = peg_states(peg);
    rollout::RenderedViews views(small_views(), 3);
    views.prefetch({{&peg, states[0]}, {&peg, states[1]}, {&peg, states[2]}});
    const auto first = views.views(peg, states[1]);
    views.prefetch({{&peg, states[1]}, {&peg, states[4]}});
    EXPECT_EQ(views.states_drawn(), 4u);    EXPECT_EQ(views.views(peg, states[1])[2].get(), first[2].get());  // carried over, not redrawn
    rollout::RenderedViews check(small_views(), 1);
    EXPECT_EQ(views.views(peg, states[4])[1]->rgb, check.views(peg, states[4])[1]->rgb);
    // A state outside the prefetch is still drawn on demand.
    EXPECT_EQ(views.views(peg, states[6])[0]->rgb, check.views(peg, states[6])[0]->rgb);
    EXPECT_EQ(views.states_drawn(), 5u);
    views.prefetch({});
    EXPECT_EQ(views.views(peg, states[7])[2]->rgb, check.views(peg, states[7])[2]->rgb);
}

}  // namespace
}  // namespace cadmate

#endif
