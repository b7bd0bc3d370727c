// The iterative methods' operator on a volume cut into blocks along the
// pipelines' x (reconstruction.h's BlockedPair, plan.h's blocked
// NativeLayout): a volume too large for one pipeline call reconstructs
// block by block.
//
// - the blocked layout: a volume in and out unchanged, every border zero;
// - forward and backward against the one-call ProjectorPair (slabs' float
//   rounding, test_slabs.cpp's tolerances), on S64 (blocks 21, 21, 21 and
//   one of a single plane), an odd-sized volume, a scan about y (pipeline x
//   is another world axis there) and a parallel beam, for the runtime's pick
//   (the column-shared form where it runs, its thin last block on the
//   generic variants) and the generic pair;
// - the adjoint identity of the blocked matched pair;
// - SIRT and CGLS, 2 iterations, against the same on the one-call pair;
// - a >2 GiB volume gets blocks a 32-bit variant indexes (planned, not run).
#include <climits>
#include <numeric>

#include <gtest/gtest.h>

#include "gjp/backward_partials.h"
#include "gjp/error.h"
#include "gjp/phantom.h"
#include "gjp/reconstruction.h"
#include "gjp/slabs.h"
#include "test_util.h"

namespace {

using namespace gjp;
using test::rel_l2;

// test_slabs.cpp measures and explains these: a block's grid is the whole
// one shifted, its sampling points rounded at other magnitudes.
constexpr double kForwardTolerance = 1e-6;
constexpr double kTransposeTolerance = 4e-6;
// Two iterations compound the rounding of both operators.
constexpr double kIterationTolerance = 1e-5;

struct BlockCase {
    std::string label;
    Scene scene;
    int64_t planes;  // per block
};

std::vector<BlockCase> cases() {
    const Scene s64 = test::subset_of_named("S64", {5, 0, 47, 90, 133, 301});
    Scene odd = s64;
    odd.volume.shape = {63, 61, 59};
    return {
        {"S64", s64, 21},                                              // 21, 21, 21, 1
        {"odd_63x61x59", odd, 29},                                     // 29, 29, 5
        {"S64_about_y", test::rotate_axes(s64, 2), 25},                // 25, 25, 14
        {"small_parallel", test::small_scene(BeamKind::parallel), 5},  // 5, 5, 5, 1
    };
}

// (forward, backward) variant pairs: the runtime's pick and the generic pair.
std::vector<std::pair<const Variant *, const Variant *>> pairs_for(const Scene &s) {
    const Variant &pick = find_variant({Model::gjp_lin, s, Backend::cpu});
    const Variant &generic = find_variant({Model::gjp_lin, s.beam, Backend::cpu});
    const Variant &generic_back = find_variant({Model::gjp_lin, s.beam, Backend::cpu, Direction::backward});
    std::vector<std::pair<const Variant *, const Variant *>> out = {
        {&pick, &default_backprojector(Model::gjp_lin, s, Backend::cpu)}};
    if (&pick != &generic) out.push_back({&generic, &generic_back});
    return out;
}

using test::random_projections;

class Blocks : public ::testing::TestWithParam<BlockCase> {};

TEST_P(Blocks, TheLayoutKeepsAVolumeAndZeroesEveryBorder) {
    const Scene &s = GetParam().scene;
    NativeLayout layout(s);
    layout.block_x = GetParam().planes;
    ASSERT_GE(layout.blocks(), 3);
    const Volume v = test::random_volume(s.volume.shape, 7u);
    std::vector<float> native(layout.size(), -1.0f);  // the border must be written too
    layout.from_volume(v, native.data());
    EXPECT_EQ(layout.to_volume(native.data()).data, v.data);
    // Every float outside the interiors is zero: the sums agree.
    const double all = std::accumulate(native.begin(), native.end(), 0.0);
    const double interior = std::accumulate(v.data.begin(), v.data.end(), 0.0);
    EXPECT_NEAR(all, interior, 1e-9 * std::abs(interior) + 1e-6);
    // The lines visit each voxel once, at its dense index.
    std::vector<int> seen(size_t(v.voxels()), 0);
    layout.for_each_line([&](size_t at, size_t dense, int64_t n) {
        for (int64_t z = 0; z < n; z++) seen[dense + size_t(z)] += native[at + size_t(z)] != -1.0f ? 1 : 0;
    });
    EXPECT_EQ(std::count(seen.begin(), seen.end(), 1), v.voxels());
}

TEST_P(Blocks, ForwardAndBackwardEqualTheOneCallPair) {
    const Scene &s = GetParam().scene;
    const Volume volume = shepp_logan(s.volume, 1);
    const Projections p = random_projections(s, 99u);
    const ViewSubset views = {3, 0, 2};
    Projections p_views(int64_t(views.size()), s.detector.rows, s.detector.cols);
    p_views.data.assign(p.data.begin(), p.data.begin() + std::ptrdiff_t(p_views.data.size()));
    for (const auto &[fwd, back] : pairs_for(s)) {
        SCOPED_TRACE(fwd->name + " / " + back->name);
        const ProjectorPair one(s, *fwd, *back);
        const BlockedPair blocked(s, *fwd, *back, GetParam().planes);
        ASSERT_GE(blocked.layout().blocks(), 3);
        EXPECT_LE(rel_l2(one.forward(volume, views), blocked.forward(volume, views)), kForwardTolerance);
        EXPECT_LE(rel_l2(one.backward(p_views, views).data, blocked.backward(p_views, views).data),
                  kTransposeTolerance);
    }
}

TEST_P(Blocks, TheBlockedMatchedPairIsItsOwnAdjoint) {
    const Scene &s = GetParam().scene;
    const auto [fwd, back] = pairs_for(s).front();
    const BlockedPair blocked(s, *fwd, *back, GetParam().planes);
    ASSERT_TRUE(blocked.matched());
    const Volume x = test::random_volume(s.volume.shape, 3u);
    const Projections y = random_projections(s, 4u);
    const Projections ax = blocked.forward(x);
    const Volume by = blocked.backward(y);
    const double left = std::inner_product(ax.data.begin(), ax.data.end(), y.data.begin(), 0.0);
    const double right = std::inner_product(x.data.begin(), x.data.end(), by.data.begin(), 0.0);
    EXPECT_NEAR(left, right, 1e-5 * std::abs(left));
}

TEST_P(Blocks, SirtAndCglsEqualTheOneCallPair) {
    const Scene &s = GetParam().scene;
    const auto [fwd, back] = pairs_for(s).front();
    const ProjectorPair one(s, *fwd, *back);
    const BlockedPair blocked(s, *fwd, *back, GetParam().planes);
    const Projections b = one.forward(shepp_logan(s.volume, 1));
    IterativeOptions o;
    o.iterations = 2;
    EXPECT_LE(rel_l2(sirt(one, b, o).volume.data, sirt(blocked, b, o).volume.data), kIterationTolerance);
    EXPECT_LE(rel_l2(cgls(one, b, o).volume.data, cgls(blocked, b, o).volume.data), kIterationTolerance);
}

INSTANTIATE_TEST_SUITE_P(Scenes, Blocks, ::testing::ValuesIn(cases()),
                         [](const auto &info) { return info.param.label; });

TEST(BlockPlanes, AVolumePastTwoGiBGetsBlocksA32BitVariantIndexes) {
    Scene s = test::subset_of_named("S64", {0});
    s.volume.shape = {1040, 1040, 520};  // 2.1 GiB of voxels
    const Variant &fwd = find_variant({Model::gjp_lin, s});
    const Variant &back = find_variant({Model::gjp_lin, s.beam, Backend::cpu, Direction::backward});
    ASSERT_FALSE(fits_one_call(s, fwd));
    const int64_t planes = block_planes(s, fwd, back, 0.0);
    NativeLayout layout(s);
    ASSERT_LT(planes, layout.shape[0]);
    layout.block_x = planes;
    EXPECT_GE(layout.blocks(), 2);
    for (int64_t b = 0; b < layout.blocks(); b++) EXPECT_LE(4.0 * double(layout.block(b).size()), double(INT32_MAX));
    // One plane more would not fit: the blocks are as large as they may be.
    NativeLayout larger = layout;
    larger.block_x = planes + 1;
    EXPECT_GT(4.0 * double(larger.block(0).size()), double(INT32_MAX));
    // Scratch for the generic transpose's partial volumes bounds them too.
    const double scratch = 4.0 * cpu_backward_workers * double(layout.block(0).size()) / 2.0;
    const int64_t fewer = block_planes(s, fwd, back, scratch);
    EXPECT_LT(fewer, planes);
    layout.block_x = fewer;
    EXPECT_LE(4.0 * cpu_backward_workers * double(layout.block(0).size()), scratch);
}

TEST(BlockPlanes, NoRoomForOnePlaneIsAnError) {
    const Scene s = test::subset_of_named("S64", {0, 1});
    const Variant &fwd = find_variant({Model::gjp_lin, s.beam, Backend::cpu});
    const Variant &back = find_variant({Model::gjp_lin, s.beam, Backend::cpu, Direction::backward});
    try {
        block_planes(s, fwd, back, 1000.0);
        FAIL() << "expected an Error";
    } catch (const Error &e) {
        EXPECT_NE(std::string(e.what()).find("not even one plane"), std::string::npos) << e.what();
    }
}

}  // namespace
