// SIRT and CGLS past memory (reconstruction.h's sirt_in_slabs and
// cgls_in_slabs): the iterate (and CGLS's directions) in the file layout,
// gone through in z-slabs, gives the iterates of the method on the one-call
// pair to float rounding.
//
// - 2 iterations (SIRT plain and non-negative; CGLS), against sirt() and
//   cgls() on the same variants, on S64 (slabs 21, 21, 21 and one of a
//   single plane), an odd-sized volume (29, 29, 1) and a scan about y (the
//   slabs cut across the pipelines' fastest axis), with the runtime's pick
//   (the column-shared form where it runs; a thin slab on the generic
//   variants);
// - the volume split by z over two processes (SplitVolume; two threads here,
//   as two MPI ranks would be): each half's run, put together, equals the
//   one-call run, for SIRT and CGLS;
// - the column sums kept whole in float32 or bfloat16, or remade per slab,
//   as the budget and the memory allow; kept in float32 or remade, the same
//   iterates, in bfloat16 within 2e-3;
// - a memory limit, not a plane count, that forces three or more slabs;
// - each iteration's residual, the sweep's and the exact one, against the
//   one-call run's;
// - bad input: projections of the wrong shape, holding NaN; CGLS on a pair
//   that is not matched.
#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <functional>
#include <limits>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "gjp/error.h"
#include "gjp/phantom.h"
#include "gjp/reconstruction.h"
#include "gjp/slabs.h"
#include "test_util.h"

namespace {

using namespace gjp;
using test::rel_l2;

// test_blocked_pair.cpp's: two iterations compound both operators'
// rounding in slabs (test_slabs.cpp measures and explains it).
constexpr double kIterationTolerance = 1e-5;

struct SlabbedCase {
    std::string label;
    Scene scene;
    int64_t planes;  // per slab
};

std::vector<SlabbedCase> cases() {
    const Scene s64 = test::subset_of_named("S64", {5, 0, 47, 90, 133, 301});
    return {
        {"S64", s64, 21},                                                // 21, 21, 21, 1
        {"odd_63x61x59", test::with_grid_shape(s64, {63, 61, 59}), 29},  // 29, 29, 1
        {"S64_about_y", test::rotate_axes(s64, 2), 25},                  // 25, 25, 14
    };
}

class SlabbedMethods : public ::testing::TestWithParam<SlabbedCase> {};

struct SirtRun {
    Volume x;
    std::vector<double> residuals;
    std::string column_sums;
};

SirtRun in_slabs(const Scene &s, const Projections &b, const IterativeOptions &o, const SlabSettings &settings) {
    const Variant &fwd = find_variant({Model::gjp_lin, s, Backend::cpu});
    const Variant &back = default_backprojector(Model::gjp_lin, s, Backend::cpu);
    SirtRun r{Volume(s.volume.shape), {}, {}};
    const IterativeResult result = sirt_in_slabs(fwd, back, s, b, o, r.x.data.data(), settings);
    for (const IterationReport &it : result.history) r.residuals.push_back(it.residual);
    r.column_sums = result.column_sums;
    return r;
}

// SIRT on the one-call pair, its column sums in float32.
SirtRun in_memory(const Scene &s, const Projections &b, IterativeOptions o) {
    const ProjectorPair one(s, find_variant({Model::gjp_lin, s, Backend::cpu}),
                            default_backprojector(Model::gjp_lin, s, Backend::cpu));
    o.column_sums_budget_bytes = 0.0;
    const IterativeResult r = sirt(one, b, o);
    EXPECT_EQ(r.column_sums, "float32");
    SirtRun out{r.volume, {}, r.column_sums};
    for (const IterationReport &it : r.history) out.residuals.push_back(it.residual);
    return out;
}

SlabSettings of_planes(int64_t planes) {
    SlabSettings settings;
    settings.memory_bytes = 1e12;
    settings.planes = planes;
    return settings;
}

void expect_same_run(const SirtRun &slabbed, const SirtRun &one) {
    EXPECT_LE(rel_l2(one.x.data, slabbed.x.data), kIterationTolerance);
    ASSERT_EQ(slabbed.residuals.size(), one.residuals.size());
    for (size_t i = 0; i < one.residuals.size(); i++)
        EXPECT_NEAR(slabbed.residuals[i], one.residuals[i], kIterationTolerance * one.residuals[i])
            << "iteration " << i + 1;
}

TEST_P(SlabbedMethods, EqualsSirtOnTheOneCallPair) {
    const Scene &s = GetParam().scene;
    const Projections b = forward(shepp_logan(s.volume, 1), s, find_variant({Model::gjp_lin, s, Backend::cpu}));
    for (bool nonnegative : {false, true}) {
        IterativeOptions o;
        o.iterations = 2;
        o.nonnegative = nonnegative;
        o.relaxation = 1.5;
        SCOPED_TRACE(nonnegative ? "non-negative" : "plain");
        const SirtRun one = in_memory(s, b, o);
        // The column sums kept whole (room for them), then remade per slab
        // in each iteration (a budget of one byte).
        const SirtRun kept = in_slabs(s, b, o, of_planes(GetParam().planes));
        EXPECT_EQ(kept.column_sums, "float32");
        expect_same_run(kept, one);
        o.column_sums_budget_bytes = 1.0;
        const SirtRun remade = in_slabs(s, b, o, of_planes(GetParam().planes));
        EXPECT_EQ(remade.column_sums, "recomputed");
        expect_same_run(remade, one);
    }
}

// CGLS in slabs: x, s and p each a volume of their own (a mapped file in
// gjp reconstruct), let go slab by slab.
SirtRun cgls_in_slabs_of(const Scene &s, const Projections &b, const IterativeOptions &o, const SlabSettings &settings,
                         size_t *let_go_calls = nullptr) {
    const Variant &fwd = find_variant({Model::gjp_lin, s, Backend::cpu});
    const Variant &back = default_backprojector(Model::gjp_lin, s, Backend::cpu);
    SirtRun r{Volume(s.volume.shape), {}, {}};
    std::vector<float> dir_s(r.x.data.size(), 7.0f), dir_p(r.x.data.size(), -3.0f);  // any values on entry
    CglsVolumes v{r.x.data.data(), dir_s.data(), dir_p.data(), [&](float *, size_t, size_t) {
                      if (let_go_calls) ++*let_go_calls;
                  }};
    const IterativeResult result = cgls_in_slabs(fwd, back, s, b, o, v, settings);
    for (const IterationReport &it : result.history) r.residuals.push_back(it.residual);
    return r;
}

SirtRun cgls_in_memory(const Scene &s, const Projections &b, const IterativeOptions &o) {
    const ProjectorPair one(s, find_variant({Model::gjp_lin, s, Backend::cpu}),
                            default_backprojector(Model::gjp_lin, s, Backend::cpu));
    const IterativeResult r = cgls(one, b, o);
    SirtRun out{r.volume, {}, {}};
    for (const IterationReport &it : r.history) out.residuals.push_back(it.residual);
    return out;
}

TEST_P(SlabbedMethods, CglsEqualsCglsOnTheOneCallPair) {
    const Scene &s = GetParam().scene;
    const Projections b = forward(shepp_logan(s.volume, 1), s, find_variant({Model::gjp_lin, s, Backend::cpu}));
    IterativeOptions o;
    o.iterations = 2;
    size_t let_go_calls = 0;
    expect_same_run(cgls_in_slabs_of(s, b, o, of_planes(GetParam().planes), &let_go_calls), cgls_in_memory(s, b, o));
    EXPECT_GT(let_go_calls, 0u);
}

INSTANTIATE_TEST_SUITE_P(Scenes, SlabbedMethods, ::testing::ValuesIn(cases()),
                         [](const auto &info) { return info.param.label; });

TEST(SlabbedMethodLimits, AMemoryLimitForcesSlabsAndTheExactResidualMatches) {
    const Scene s = test::subset_of_named("S64", {0, 40, 80, 120});
    const Variant &fwd = find_variant({Model::gjp_lin, s, Backend::cpu});
    const Variant &back = default_backprojector(Model::gjp_lin, s, Backend::cpu);
    // Room for a pipeline call on a third of the volume.
    const double third = 4.0 * double(NativeLayout(slab_scene(s, {0, 22})).size());
    SlabSettings settings;
    settings.memory_bytes = 4.0 * third * (1.0 + scratch_volumes(back));
    IterativeOptions o;
    o.iterations = 2;
    o.exact_residual = true;
    o.column_sums_budget_bytes = 1.0;  // (remade: all the memory for the slabs)
    ASSERT_GE(plan_sirt_in_slabs(s, fwd, back, settings, o.column_sums_budget_bytes).slabs.size(), 3u);
    size_t slabs_done = 0;
    settings.progress = [&](size_t, size_t, const ZSlab &) { slabs_done++; };
    const Projections b = forward(shepp_logan(s.volume, 1), s, find_variant({Model::gjp_lin, s, Backend::cpu}));
    expect_same_run(in_slabs(s, b, o, settings), in_memory(s, b, o));
    EXPECT_GT(slabs_done, 0u);
}

// Kept in bfloat16 (within 0.4% each), the column sums scale each voxel's
// step a little differently, so the iterates differ a little.
TEST(SlabbedMethodLimits, ColumnSumsKeptInSixteenBitsChangeTheIteratesALittle) {
    const Scene s = test::subset_of_named("S64", {5, 0, 47, 90, 133, 301});
    const Projections b = forward(shepp_logan(s.volume, 1), s, find_variant({Model::gjp_lin, s, Backend::cpu}));
    IterativeOptions o;
    o.iterations = 2;
    o.column_sums_budget_bytes = 2.0 * double(s.volume.voxels());
    const SirtRun sixteen = in_slabs(s, b, o, of_planes(21));
    EXPECT_EQ(sixteen.column_sums, "bfloat16");
    const double change = rel_l2(in_memory(s, b, o).x.data, sixteen.x.data);
    EXPECT_GT(change, 1e-5);
    EXPECT_LT(change, 2e-3);
}

TEST(SlabbedMethodLimits, TheColumnSumsAreKeptOnlyBesideRoomForOnePlane) {
    const Scene s = test::subset_of_named("S64", {0, 40, 80, 120});
    const Variant &fwd = find_variant({Model::gjp_lin, s, Backend::cpu});
    const Variant &back = default_backprojector(Model::gjp_lin, s, Backend::cpu);
    const double voxels = double(s.volume.voxels());
    SlabSettings settings;
    settings.memory_bytes = 3.0 * 4.0 * voxels;
    EXPECT_EQ(plan_sirt_in_slabs(s, fwd, back, settings, 0.0).column_sums, "float32");
    EXPECT_EQ(plan_sirt_in_slabs(s, fwd, back, settings, 3.0 * voxels).column_sums, "bfloat16");
    EXPECT_EQ(plan_sirt_in_slabs(s, fwd, back, settings, voxels).column_sums, "recomputed");
    // Only where a plane still fits beside them (here in half of memory).
    const double plane = 4.0 * double(NativeLayout(slab_scene(s, {0, 1})).size());
    settings.memory_bytes = 2.0 * voxels + 4.0 * plane * (1.0 + scratch_volumes(back)) - 1.0;
    ASSERT_GE(settings.memory_bytes, 4.0 * voxels);
    EXPECT_EQ(plan_sirt_in_slabs(s, fwd, back, settings, 0.0).column_sums, "recomputed");
}

TEST(SlabbedMethodLimits, BadMeasurementsAreErrors) {
    const Scene s = test::subset_of_named("S64", {0, 40});
    const Variant &fwd = find_variant({Model::gjp_lin, s, Backend::cpu});
    const Variant &back = default_backprojector(Model::gjp_lin, s, Backend::cpu);
    std::vector<float> x(size_t(s.volume.voxels()));
    IterativeOptions o;
    o.iterations = 1;
    const Projections wrong(3, s.detector.rows, s.detector.cols);
    EXPECT_THROW(sirt_in_slabs(fwd, back, s, wrong, o, x.data(), of_planes(20)), Error);
    Projections nan(s.n_angles(), s.detector.rows, s.detector.cols);
    nan.data[7] = std::numeric_limits<float>::quiet_NaN();
    EXPECT_THROW(sirt_in_slabs(fwd, back, s, nan, o, x.data(), of_planes(20)), Error);
    EXPECT_THROW(sirt_in_slabs(back, back, s, Projections(s.n_angles(), s.detector.rows, s.detector.cols), o, x.data(),
                               of_planes(20)),
                 Error);
}

TEST(SlabbedMethodLimits, CglsRefusesAPairThatIsNotMatched) {
    const Scene s = test::subset_of_named("S64", {0, 40});
    const Variant &fwd = find_variant({Model::gjp_lin, s, Backend::cpu});
    const Variant &voxel_driven = default_backprojector(Model::voxel_driven, s, Backend::cpu);
    std::vector<float> x(size_t(s.volume.voxels())), dir_s(x.size()), dir_p(x.size());
    IterativeOptions o;
    o.iterations = 1;
    try {
        cgls_in_slabs(fwd, voxel_driven, s, Projections(s.n_angles(), s.detector.rows, s.detector.cols), o,
                      {x.data(), dir_s.data(), dir_p.data(), {}}, of_planes(20));
        FAIL() << "no error";
    } catch (const Error &e) {
        EXPECT_TRUE(test::contains_ci(e.what(), "matched projector pair")) << e.what();
    }
}

// An all-reduce among `parties` threads, as MPI_Allreduce among ranks: each
// party's values combined, on every party. (Two buffers by round parity: a
// party may start the next round while another still reads this one's.)
class AllReduce {
public:
    explicit AllReduce(int parties) : parties_(parties) {}
    void combine(std::vector<double> &values, const std::function<double(double, double)> &op) {
        std::unique_lock<std::mutex> lock(m_);
        const unsigned round = round_;
        std::vector<double> &acc = acc_[round % 2];
        if (arrived_ == 0) acc = values;
        else
            for (size_t i = 0; i < values.size(); i++) acc[i] = op(acc[i], values[i]);
        if (++arrived_ == parties_) {
            arrived_ = 0;
            round_++;
            cv_.notify_all();
        } else {
            cv_.wait(lock, [&] { return round_ != round; });
        }
        values = acc;
    }

private:
    const int parties_;
    std::mutex m_;
    std::condition_variable cv_;
    int arrived_ = 0;
    unsigned round_ = 0;
    std::vector<double> acc_[2];
};

SplitVolume split_among(AllReduce &all) {
    auto plus = [](double a, double b) { return a + b; };
    return {[&all, plus](float *p, size_t n) {
                std::vector<double> v(p, p + n);
                all.combine(v, plus);
                std::copy(v.begin(), v.end(), p);
            },
            [&all](float value) {
                std::vector<double> v{value};
                all.combine(v, [](double a, double b) { return std::max(a, b); });
                return float(v[0]);
            },
            [&all, plus](double value) {
                std::vector<double> v{value};
                all.combine(v, plus);
                return v[0];
            }};
}

// The volume's z planes split over two processes (threads here), each
// running the method on its own planes: together, the one-call run.
TEST(SlabbedMethodLimits, AVolumeSplitOverTwoProcessesGivesTheOneCallRun) {
    const Scene s = test::subset_of_named("S64", {5, 0, 47, 90, 133, 301});
    const Variant &fwd = find_variant({Model::gjp_lin, s, Backend::cpu});
    const Variant &back = default_backprojector(Model::gjp_lin, s, Backend::cpu);
    const Projections b = forward(shepp_logan(s.volume, 1), s, fwd);
    IterativeOptions o;
    o.iterations = 2;
    const size_t plane = size_t(s.volume.shape[0] * s.volume.shape[1]);
    const ZSlab halves[2] = {{0, 27}, {27, s.volume.shape[2] - 27}};
    for (const bool cgls_method : {false, true}) {
        SCOPED_TRACE(cgls_method ? "cgls" : "sirt");
        Volume x(s.volume.shape);
        AllReduce all(2);
        const SplitVolume split = split_among(all);
        std::vector<double> residuals[2];
        auto half = [&](int k) {
            const Scene mine = slab_scene(s, halves[k]);
            float *xk = x.data.data() + size_t(halves[k].z0) * plane;
            IterativeResult r;
            if (cgls_method) {
                std::vector<float> dir_s(size_t(mine.volume.voxels())), dir_p(dir_s.size());
                r = cgls_in_slabs(fwd, back, mine, b, o, {xk, dir_s.data(), dir_p.data(), {}}, of_planes(10), {},
                                  &split);
            } else {
                r = sirt_in_slabs(fwd, back, mine, b, o, xk, of_planes(10), {}, &split);
            }
            for (const IterationReport &it : r.history) residuals[k].push_back(it.residual);
        };
        std::thread other(half, 1);
        half(0);
        other.join();
        const SirtRun one = cgls_method ? cgls_in_memory(s, b, o) : in_memory(s, b, o);
        EXPECT_LE(rel_l2(one.x.data, x.data), kIterationTolerance);
        for (int k = 0; k < 2; k++) {
            ASSERT_EQ(residuals[k].size(), one.residuals.size());
            for (size_t i = 0; i < one.residuals.size(); i++)
                EXPECT_NEAR(residuals[k][i], one.residuals[i], kIterationTolerance * one.residuals[i]);
        }
    }
}

}  // namespace
