// The plain C++ loop of Algorithm 1 (tools/baselines), the benchmark's
// hand-written reference point, against the independent double-precision
// reference (tests/reference): it must compute the same projector.
#include <gtest/gtest.h>

#include "algorithm1.h"
#include "gjp/error.h"
#include "plain_loop.h"
#include "test_util.h"

namespace gjp::test {
namespace {

struct Case {
    std::string label;
    Scene scene;
};

std::vector<Case> cases() {
    return {{"small_cone", small_scene(BeamKind::cone)},
            {"small_parallel", small_scene(BeamKind::parallel)},
            {"S32_four_views", subset_of_named("S32", {0, 45, 90, 301})},
            {"P32_four_views", subset_of_named("P32", {0, 45, 90, 301})}};
}

class PlainLoop : public ::testing::TestWithParam<std::string> {};

TEST_P(PlainLoop, AgreesWithTheDoubleReference) {
    for (const Case &c : cases()) {
        SCOPED_TRACE(c.label);
        const Volume volume = random_volume(c.scene.volume.shape);
        const Projections want = reference_forward(volume, c.scene, GetParam());
        const Projections got = plain_loop_forward(volume, c.scene, GetParam());
        ASSERT_EQ(got.data.size(), want.data.size());
        EXPECT_LT(rel_l2(want, got), 1e-5);
    }
}

INSTANTIATE_TEST_SUITE_P(Models, PlainLoop, ::testing::Values("gjp-lin", "gjp-spl"),
                         [](const auto &info) { return param_name(info.param); });

TEST(PlainLoopBadInput, NamesTheProblem) {
    const Scene scene = small_scene(BeamKind::cone);
    EXPECT_THROW(plain_loop_forward(Volume({3, 3, 3}), scene, "gjp-lin"), Error);
    EXPECT_THROW(plain_loop_forward(random_volume(scene.volume.shape), scene, "pencil"), Error);
}

}  // namespace
}  // namespace gjp::test
