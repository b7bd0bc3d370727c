// Volumes in z-slabs (runtime/include/gjp/slabs.h): a projection run slab by
// slab, under a memory limit that forces three or more slabs, equals the one
// call over the whole volume.
//
// - forward and backward, every model's generic variant and the runtime's
//   pick for the scene (the column-shared form where it runs), and the
//   voxel-driven backprojector, on S64 (slabs 21, 21, 21 and one of a single
//   plane), an odd-sized volume, S128, and scans about x and y (the slabs cut
//   across the pipelines' fastest axis there), against the one call
//   (kTolerance below says how close) and, forward, against the
//   double-precision reference;
// - several pipeline calls per slab (views_per_call), views out of order;
// - the slab grid puts every voxel centre where the whole grid has it;
// - a >2 GiB volume is cut into slabs a 32-bit variant indexes (no volume
//   allocated: the plan only);
// - bad input: a memory limit too small for one plane, a mapped file of the
//   wrong size, an output not committed leaves no file;
// - a volume written slab by slab to .tif, .exr and .raw (SlabbedVolumeOutput:
//   the image formats through a scratch .raw, then plane by plane) reads back
//   as written, leaves no scratch file, and nothing at all without commit();
//   the planes are asked for in order, twice (written, then checked).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "algorithm1.h"
#include "gjp/backward_partials.h"
#include "gjp/error.h"
#include "gjp/image_io.h"
#include "gjp/mapped_file.h"
#include "gjp/phantom.h"
#include "gjp/plan.h"
#include "gjp/slabs.h"
#include "gjp/volume_output.h"
#include "test_util.h"

namespace {

using namespace gjp;
using test::rel_l2;

// A slab's grid is the whole grid shifted by z0 planes, so its sampling
// points are the same points with their coordinates rounded at other
// magnitudes (about 1e-7 of the grid size each). Measured on the AMD EPYC
// (Zen 4) VM: GJP forward 0.3-0.7e-6 against the one call; the pencil beam
// up to 3.6e-6 (Siddon's lengths move by the rounding at every voxel face,
// where interpolation smooths it); the backprojectors up to 2.7e-6 on
// random projections (a ray's deposit moves between two voxels by the
// rounding, at full weight; the voxel-driven one's detector coordinates are
// affine in the slab's grid).
// Each stays as close to the double reference as the one call.
constexpr double kTolerance = 1e-6;
constexpr double kPencilTolerance = 5e-6;
constexpr double kTransposeTolerance = 4e-6;
// test_against_reference.cpp's tolerance, which explains it.
constexpr double kReferenceTolerance = 1e-5;

struct SlabCase {
    std::string label;
    Scene scene;
    int64_t planes;  // per slab, forced through the memory limit
};

std::vector<SlabCase> cases() {
    const Scene s64 = test::subset_of_named("S64", {5, 0, 47, 90, 133, 301});
    return {
        {"S64", s64, 21},                                                // 21, 21, 21, 1
        {"odd_63x61x59", test::with_grid_shape(s64, {63, 61, 59}), 29},  // 29, 29, 1
        {"S128", test::subset_of_named("S128", {7, 100, 250, 3}), 50},   // 50, 50, 28
        {"S64_about_x", test::rotate_axes(s64, 1), 20},                  // 20, 20, 20, 4
        {"S64_about_y", test::rotate_axes(s64, 2), 25},                  // 25, 25, 14
        {"small_parallel", test::small_scene(BeamKind::parallel), 5},    // 5, 5, 5, 1
    };
}

size_t image_floats(const Scene &s) {
    return size_t(s.detector.rows * s.detector.cols);
}

// A memory limit under which `planes` planes per slab are the most that fit.
SlabSettings settings_for(const Scene &s, const Variant &v, int64_t planes, int64_t views_per_call) {
    SlabSettings settings;
    settings.views_per_call = views_per_call;
    const bool forward = v.direction == Direction::forward;
    const bool summed = !forward && views_per_call < s.n_angles();
    const double slab = 4.0 * double(NativeLayout(slab_scene(s, {0, planes}), pipeline_axes(s)).size());
    const double next = 4.0 * double(NativeLayout(slab_scene(s, {0, planes + 1}), pipeline_axes(s)).size());
    const double stack = forward ? 4.0 * double(views_per_call) * double(image_floats(s)) : 0.0;
    // The generic CPU transposes hold their partial volumes beside the slab.
    const bool partials = !forward && v.model != Model::voxel_driven && v.form == Form::generic;
    const double volumes = (summed ? 2.0 : 1.0) + (partials ? cpu_backward_workers : 0);
    settings.memory_bytes = 0.5 * (slab + next) * volumes + stack;
    return settings;
}

// The variants a case runs: each model's generic one and the runtime's pick.
std::vector<const Variant *> variants_for(const Scene &s, Direction direction) {
    std::vector<const Variant *> out;
    const std::vector<Model> models = direction == Direction::forward
                                          ? std::vector<Model>{Model::gjp_lin, Model::gjp_spl, Model::pencil}
                                          : std::vector<Model>{Model::gjp_lin, Model::gjp_spl, Model::voxel_driven};
    for (Model m : models) {
        if (m == Model::voxel_driven && s.beam != BeamKind::cone) continue;
        const Variant *generic = query_variant({m, s.beam, Backend::cpu, direction});
        const Variant *pick = query_variant({m, s, Backend::cpu, direction});
        if (generic) out.push_back(generic);
        if (pick && pick != generic) out.push_back(pick);
    }
    return out;
}

class Slabs : public ::testing::TestWithParam<SlabCase> {};

TEST_P(Slabs, ForwardEqualsOneCall) {
    const Scene &s = GetParam().scene;
    // A dense object across every slab boundary (the phantom's edges sharp:
    // no supersampling).
    const Volume volume = shepp_logan(s.volume, 1);
    const ViewSubset views = {3, 0, 2, 1};
    const auto variants = variants_for(s, Direction::forward);
    ASSERT_FALSE(variants.empty());
    for (const Variant *v : variants) {
        SCOPED_TRACE(v->name);
        const SlabSettings settings = settings_for(s, *v, GetParam().planes, 3);
        const std::vector<ZSlab> slabs = plan_z_slabs(s, *v, settings);
        ASSERT_GE(slabs.size(), 3u);
        EXPECT_EQ(slabs[0].nz, GetParam().planes);
        const Projections whole = ForwardPlan(*v, s).forward(volume, views);
        Projections slabbed(int64_t(views.size()), s.detector.rows, s.detector.cols);
        size_t reported = 0;
        SlabSettings counting = settings;
        counting.progress = [&](size_t done, size_t count, const ZSlab &) {
            EXPECT_EQ(done, ++reported);
            EXPECT_EQ(count, slabs.size());
        };
        forward_in_slabs(*v, s, volume.data.data(), views, slabbed.data.data(), counting);
        EXPECT_EQ(reported, slabs.size());
        EXPECT_LE(rel_l2(whole, slabbed), v->model == Model::pencil ? kPencilTolerance : kTolerance);
        if (test::reference_knows(v->model) && s.volume.voxels() <= 64 * 64 * 64) {
            Scene subset = s;
            subset.views.clear();
            for (int64_t k : views) subset.views.push_back(s.views[size_t(k)]);
            EXPECT_LE(rel_l2(reference::reference_forward(volume, subset, v->model), slabbed), kReferenceTolerance);
        }
    }
}

TEST_P(Slabs, KeptSlabsGiveForwardInSlabsResultRunAfterRun) {
    // SlabbedForwardProjector (the slabs copied and planned once, as gjp
    // bench --scaling times S1024) gives forward_in_slabs's floats, every
    // run, whatever the stack held before.
    Scene s = GetParam().scene;
    s.views = {s.views[3], s.views[0], s.views[2], s.views[1]};
    const Volume volume = shepp_logan(s.volume, 1);
    for (const Variant *v : variants_for(s, Direction::forward)) {
        SCOPED_TRACE(v->name);
        const SlabSettings settings = settings_for(s, *v, GetParam().planes, 3);
        Projections once(s.n_angles(), s.detector.rows, s.detector.cols);
        forward_in_slabs(*v, s, volume.data.data(), all_views(s.n_angles()), once.data.data(), settings);
        SlabbedForwardProjector kept(*v, s, volume.data.data(), settings);
        EXPECT_EQ(kept.slab_count(), plan_z_slabs(s, *v, settings).size());
        ASSERT_GE(kept.slab_count(), 3u);
        for (int run = 0; run < 2; run++) {
            Projections again(s.n_angles(), s.detector.rows, s.detector.cols);
            std::fill(again.data.begin(), again.data.end(), run == 0 ? NAN : 7.0f);
            kept.run(again.data.data());
            EXPECT_EQ(again.data, once.data) << "run " << run;
        }
    }
}

TEST_P(Slabs, BackwardEqualsOneCall) {
    const Scene &s = GetParam().scene;
    const ViewSubset views = {1, 3, 0, 2};
    Projections p(int64_t(views.size()), s.detector.rows, s.detector.cols);
    p.data = test::random_volume({s.detector.cols, s.detector.rows, int64_t(views.size())}, 99u).data;
    const auto variants = variants_for(s, Direction::backward);
    ASSERT_FALSE(variants.empty());
    for (const Variant *v : variants) {
        SCOPED_TRACE(v->name);
        // Two calls per slab (3 + 1 views): the second one is summed in.
        const SlabSettings settings = settings_for(s, *v, GetParam().planes, 3);
        ASSERT_GE(plan_z_slabs(s, *v, settings).size(), 3u);
        const Volume whole = BackwardPlan(*v, s).backward(p, views);
        Volume slabbed(s.volume.shape);
        std::fill(slabbed.data.begin(), slabbed.data.end(), -1.0f);  // every voxel must be written
        backward_in_slabs(*v, s, p.data.data(), views, slabbed.data.data(), settings);
        EXPECT_LE(rel_l2(whole.data, slabbed.data), kTransposeTolerance);
    }
}

INSTANTIATE_TEST_SUITE_P(Scenes, Slabs, ::testing::ValuesIn(cases()),
                         [](const auto &info) { return info.param.label; });

TEST(SlabGrid, VoxelCentresStayWhereTheWholeGridHasThem) {
    const Scene s = test::small_scene(BeamKind::cone);
    for (const ZSlab slab : {ZSlab{0, 5}, ZSlab{5, 5}, ZSlab{15, 1}}) {
        const Scene part = slab_scene(s, slab);
        EXPECT_EQ(part.volume.shape[2], slab.nz);
        for (int64_t k = 0; k < slab.nz; k++)
            for (int j = 0; j < 3; j++)
                EXPECT_NEAR(part.volume.voxel_centre(3, 7, double(k))[size_t(j)],
                            s.volume.voxel_centre(3, 7, double(slab.z0 + k))[size_t(j)], 1e-9);
    }
    EXPECT_THROW(slab_scene(s, {10, 7}), Error);  // past the 16 planes
    EXPECT_THROW(z_slabs(16, 0), Error);
}

TEST(SlabGrid, AVolumePastTwoGiBIsCutIntoSlabsA32BitVariantIndexes) {
    Scene s = test::subset_of_named("S64", {0});
    s.volume.shape = {1040, 1040, 520};  // 2.1 GiB of voxels, 2.2 with the border
    const Variant &v = find_variant({Model::gjp_lin, s});
    ASSERT_FALSE(fits_one_call(s, v));
    SlabSettings settings;
    settings.memory_bytes = 16.0 * (1 << 30);
    const std::vector<ZSlab> slabs = plan_z_slabs(s, v, settings);
    ASSERT_GE(slabs.size(), 2u);
    int64_t next = 0;
    for (const ZSlab &slab : slabs) {
        EXPECT_EQ(slab.z0, next);
        next += slab.nz;
        const Scene part = slab_scene(s, slab);
        EXPECT_TRUE(fits_one_call(part, v));
        EXPECT_LE(4.0 * double(NativeLayout(part, pipeline_axes(s)).size()), double(INT32_MAX));
    }
    EXPECT_EQ(next, 520);
    // The generic transpose's partial volumes, in one buffer, stay under 2 GiB too.
    const Variant &back = find_variant({Model::gjp_lin, s.beam, Backend::cpu, Direction::backward});
    for (const ZSlab &slab : plan_z_slabs(s, back, settings))
        EXPECT_LE(4.0 * cpu_backward_workers * double(NativeLayout(slab_scene(s, slab), pipeline_axes(s)).size()),
                  double(INT32_MAX));
}

TEST(SlabGrid, AMemoryLimitTooSmallForOnePlaneIsAnError) {
    const Scene s = test::subset_of_named("S64", {0, 1});
    const Variant &v = find_variant({Model::gjp_lin, s});
    SlabSettings settings;
    settings.memory_bytes = 10000;
    try {
        plan_z_slabs(s, v, settings);
        FAIL() << "no error";
    } catch (const Error &e) {
        EXPECT_TRUE(test::contains_ci(e.what(), "too small for one slab")) << e.what();
        EXPECT_TRUE(test::contains_ci(e.what(), "9.77 KiB")) << e.what();
    }
}

class MappedFiles : public ::testing::Test {
protected:
    std::filesystem::path dir =
        std::filesystem::temp_directory_path() / ("gjp-test-slabs-" + std::to_string(::getpid()));
    void SetUp() override { std::filesystem::create_directories(dir); }
    void TearDown() override { std::filesystem::remove_all(dir); }
};

TEST_F(MappedFiles, AVolumeOfTheWrongSizeIsRefused) {
    const std::string path = (dir / "short.raw").string();
    std::ofstream(path, std::ios::binary).write("\0\0\0\0\0\0\0\0", 8);
    try {
        MappedRawVolume v(path, {2, 2, 1});
        FAIL() << "no error";
    } catch (const Error &e) {
        EXPECT_TRUE(test::contains_ci(e.what(), "does not match shape 2x2x1")) << e.what();
    }
    EXPECT_THROW(MappedRawVolume((dir / "absent.raw").string(), {2, 2, 1}), Error);
}

TEST_F(MappedFiles, AnOutputAppearsOnlyWhenCommitted) {
    const std::string path = (dir / "out.raw").string();
    {
        MappedRawOutput out(path, 1000);
        out.data()[999] = 2.5f;
    }
    EXPECT_FALSE(std::filesystem::exists(path));
    EXPECT_TRUE(std::filesystem::is_empty(dir)) << "the temporary file stayed";
    {
        MappedRawOutput out(path, 1000);
        for (int i = 0; i < 1000; i++) out.data()[i] = float(i);
        out.flush(0, 500);
        out.commit();
    }
    ASSERT_EQ(std::filesystem::file_size(path), 4000u);
    const MappedRawVolume back(path, {10, 10, 10});
    for (int i = 0; i < 1000; i++) ASSERT_EQ(back.data()[i], float(i));
}

// Slab by slab into every volume format: the floats read back exactly,
// and the directory holds the output alone (the scratch .raw is gone).
TEST_F(MappedFiles, AVolumeWrittenSlabBySlabReadsBackInEveryFormat) {
    const std::array<int64_t, 3> shape{5, 4, 7};
    const size_t plane = size_t(shape[0] * shape[1]);
    for (const char *name : {"out.tif", "out.exr", "out.raw"}) {
        const std::string path = (dir / name).string();
        std::vector<float> want(plane * size_t(shape[2]));
        for (size_t i = 0; i < want.size(); i++) want[i] = std::sin(0.37f * float(i)) * float(i);
        {
            SlabbedVolumeOutput out(path, shape);
            EXPECT_EQ(out.through_scratch(), !is_raw_path(path)) << name;
            for (int64_t z0 = 0; z0 < shape[2]; z0 += 3) {  // slabs of 3, 3 and 1 planes
                const int64_t nz = std::min<int64_t>(3, shape[2] - z0);
                std::copy_n(want.begin() + std::ptrdiff_t(size_t(z0) * plane), size_t(nz) * plane,
                            out.data() + size_t(z0) * plane);
                out.flush(size_t(z0) * plane, size_t(nz) * plane);
            }
            out.commit();
        }
        const Volume back = read_volume(path, shape);
        ASSERT_EQ(back.data.size(), want.size()) << name;
        for (size_t i = 0; i < want.size(); i++) ASSERT_EQ(back.data[i], want[i]) << name << " at " << i;
        std::vector<std::string> left;
        for (const auto &entry : std::filesystem::directory_iterator(dir)) left.push_back(entry.path().filename());
        EXPECT_EQ(left, std::vector<std::string>{name}) << "the scratch file stayed";
        std::filesystem::remove(path);
    }
}

TEST_F(MappedFiles, AVolumeOutputNotCommittedLeavesNothing) {
    const std::string path = (dir / "out.tif").string();
    {
        SlabbedVolumeOutput out(path, {4, 4, 4});
        out.data()[63] = 1.0f;
    }
    EXPECT_TRUE(std::filesystem::is_empty(dir)) << "a file stayed";
}

TEST_F(MappedFiles, PlanesAreAskedForInOrderToWriteAndThenToCheck) {
    const std::array<int64_t, 3> shape{3, 2, 4};
    std::vector<float> planes(size_t(3 * 2 * 4), 1.5f);
    std::vector<int64_t> asked;
    write_volume_planes((dir / "v.tif").string(), shape, [&](int64_t z) {
        asked.push_back(z);
        return planes.data() + size_t(z) * 6;
    });
    EXPECT_EQ(asked, (std::vector<int64_t>{0, 1, 2, 3, 0, 1, 2, 3}));
    try {
        write_volume_planes((dir / "v.raw").string(), shape, [&](int64_t) { return planes.data(); });
        FAIL() << "no error";
    } catch (const Error &e) {
        EXPECT_TRUE(test::contains_ci(e.what(), "memory map")) << e.what();
    }
}

}  // namespace
