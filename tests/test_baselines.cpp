// The plain C++ loop of Algorithm 1 and the hand-written SIMD kernel of the
// column-shared case (tools/baselines), the benchmark's hand-written
// reference points, against the independent double-precision reference
// (tests/reference): they must compute the same projector.
#include <gtest/gtest.h>

#include "algorithm1.h"
#include "gjp/error.h"
#include "hand_simd.h"
#include "plain_loop.h"
#include "stiff_cases.h"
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
        const Projections want = reference_forward(volume, c.scene, parse_kind<Model>(GetParam()));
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

// ---- the hand SIMD kernel (hand_simd.h) -------------------------------------

// An odd-sized scene: a 23 x 19 x 13 anisotropic, off-centre volume, a
// 37-row x 29-column detector (37 a multiple of neither 8 nor 16) that reaches
// past the volume on all four sides, so rays miss it, graze its faces and
// leave through its top and bottom. Cone or parallel, 7 views over 360
// degrees (one at a quarter turn: x drives there, y at 0).
Scene odd_scene(BeamKind beam) {
    Scene s;
    s.name = beam == BeamKind::cone ? "odd-cone" : "odd-parallel";
    s.beam = beam;
    s.volume.shape = {23, 19, 13};
    s.volume.spacing = {0.9, 1.2, 1.1};
    s.volume.offset = {-1.3, 0.8, 2.1};
    s.detector.rows = 37;
    s.detector.cols = 29;
    s.views =
        beam == BeamKind::cone ? circular_cone_rows(45.0, 90.0, 1.9, 0.85, 7) : circular_parallel_rows(1.05, 0.45, 7);
    s.views.push_back(beam == BeamKind::cone ? circular_cone_rows(45.0, 90.0, 1.9, 0.85, 4)[1]
                                             : circular_parallel_rows(1.05, 0.45, 4)[1]);
    return s;
}

// Rows about 2.7 voxels apart in a volume tall enough for them: the row
// vectors span more than their window (AVX2 and AVX-512), so the kernel
// gathers instead (the exact fall-back).
Scene sparse_rows_scene() {
    Scene s = odd_scene(BeamKind::cone);
    s.name = "sparse-rows";
    s.volume.shape[2] = 61;
    s.detector.rows = 19;
    s.views = circular_cone_rows(45.0, 90.0, 1.9, 6.0, 5);
    return s;
}

// A scan about x: the odd cone scene with its axes relabelled so that the
// rows step along world x (the kernel relabels it back, as the runtime does).
Scene about_x_scene() {
    AxisOrder order;
    order.world = {2, 0, 1};  // new world x, y, z = old z, x, y: the rotation axis becomes x
    Scene s = relabel_axes(odd_scene(BeamKind::cone), order);
    s.name = "odd-cone-about-x";
    return s;
}

// A helical scan: the odd cone scene with source and detector rising 1.7 mm
// per view (the rows still step along z, so the columns share their line).
Scene helical_scene() {
    Scene s = odd_scene(BeamKind::cone);
    s.name = "odd-helical";
    for (size_t k = 0; k < s.views.size(); k++) {
        s.views[k][2] += 1.7 * double(k) - 5.0;
        s.views[k][5] += 1.7 * double(k) - 5.0;
    }
    return s;
}

std::vector<Case> hand_simd_cases() {
    std::vector<Case> out = cases();
    out.push_back({"odd_cone", odd_scene(BeamKind::cone)});
    out.push_back({"odd_parallel", odd_scene(BeamKind::parallel)});
    out.push_back({"sparse_rows", sparse_rows_scene()});
    out.push_back({"about_x", about_x_scene()});
    out.push_back({"helical", helical_scene()});
    out.push_back({"S48_three_views", subset_of_named("S48", {7, 130, 222})});
    return out;
}

struct HandSimdParam {
    std::string isa, model;
};

class HandSimd : public ::testing::TestWithParam<HandSimdParam> {};

TEST_P(HandSimd, AgreesWithTheDoubleReference) {
    const HandSimdParam p = GetParam();
    const std::vector<std::string> isas = hand_simd_isas();
    if (std::find(isas.begin(), isas.end(), p.isa) == isas.end()) GTEST_SKIP() << "this CPU does not run " << p.isa;
    for (const Case &c : hand_simd_cases()) {
        SCOPED_TRACE(c.label);
        ASSERT_EQ(hand_simd_refusal(c.scene), "");
        const Volume volume = random_volume(c.scene.volume.shape);
        const Projections want = reference_forward(volume, c.scene, parse_kind<Model>(p.model));
        HandSimdProjector h(volume, c.scene, p.isa, p.model);
        EXPECT_EQ(h.isa(), p.isa);
        h.run();
        ASSERT_EQ(h.result().data.size(), want.data.size());
        EXPECT_LT(rel_l2(want, h.result()), 1e-5);
        // Repeated runs give the same result (the accumulators start again).
        const Projections first = h.result();
        h.run();
        EXPECT_EQ(first.data, h.result().data);
    }
}

INSTANTIATE_TEST_SUITE_P(IsasAndModels, HandSimd,
                         ::testing::Values(HandSimdParam{"avx2", "gjp-lin"}, HandSimdParam{"avx512", "gjp-lin"},
                                           HandSimdParam{"avx2", "gjp-spl"}, HandSimdParam{"avx512", "gjp-spl"}),
                         [](const auto &info) { return info.param.isa + "_" + param_name(info.param.model); });

TEST(HandSimdIsa, WidestByDefault) {
    const std::vector<std::string> isas = hand_simd_isas();
    if (isas.empty()) GTEST_SKIP() << "this CPU runs neither AVX2 nor AVX-512";
    const Scene scene = small_scene(BeamKind::cone);
    EXPECT_EQ(HandSimdProjector(random_volume(scene.volume.shape), scene).isa(), isas.front());
}

// Scenes outside the column-shared case are refused, naming why (no fall-back).
TEST(HandSimdRefuses, ScenesWhoseColumnsDoNotShareTheirLine) {
    // S64 with its detector tilted about the beam: v gains an x/y part.
    Scene tilted = subset_of_named("S64", {0, 45, 90});
    for (GeometryRow &g : tilted.views) {
        const double c = std::cos(0.2), sn = std::sin(0.2);
        const std::array<double, 3> u{g[6], g[7], g[8]}, v{g[9], g[10], g[11]};
        for (int k = 0; k < 3; k++) {
            g[6 + k] = c * u[k] + sn * v[k];
            g[9 + k] = -sn * u[k] + c * v[k];
        }
    }
    const Scene random = stiff::random_scene(BeamKind::cone, small_grid(), 5, 77u);
    for (const Scene &s : {tilted, random}) {
        SCOPED_TRACE(s.name);
        const std::string why = hand_simd_refusal(s);
        EXPECT_TRUE(contains_ci(why, "not handled")) << why;
        EXPECT_TRUE(contains_ci(why, "rows")) << why;
        try {
            hand_simd_forward(random_volume(s.volume.shape), s);
            ADD_FAILURE() << "no error";
        } catch (const Error &e) {
            EXPECT_EQ(std::string(e.what()), why);
        }
    }
}

TEST(HandSimdBadInput, NamesTheProblem) {
    const Scene scene = small_scene(BeamKind::cone);
    EXPECT_THROW(hand_simd_forward(Volume({3, 3, 3}), scene), Error);
    EXPECT_THROW(hand_simd_forward(random_volume(scene.volume.shape), scene, "", "pencil"), Error);
    EXPECT_THROW(hand_simd_forward(random_volume(scene.volume.shape), scene, "sse9"), Error);
}

}  // namespace
}  // namespace gjp::test
