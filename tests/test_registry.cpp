// How the runtime picks a variant for a scene: the scene's own rays decide
// which driving axes occur and whether a detector column's rows share their
// in-plane line (the column-shared form); each expected value below follows
// from the scene's geometry by hand.
#include <gtest/gtest.h>

#include <HalideRuntime.h>

#include <cmath>
#include <map>
#include <set>

#include "algorithm1.h"
#include "gjp/cross_validation.h"

#include "gjp/backward.h"
#include "gjp/error.h"
#include "gjp/forward.h"
#include "gjp/opencl_devices.h"
#include "gjp/plan.h"
#include "gjp/reconstruction.h"
#include "gjp/registry.h"
#include "gjp/scene_analysis.h"
#include "test_util.h"

namespace gjp {
namespace {

// S64 with its detector tilted about the beam: v gains an x/y component, so a
// column's rows no longer share their in-plane line.
Scene tilted_s64() {
    Scene s = test::subset_of_named("S64", {0, 45, 90});
    for (GeometryRow &g : s.views) {
        const double c = std::cos(0.2), sn = std::sin(0.2);
        const std::array<double, 3> u{g[6], g[7], g[8]}, v{g[9], g[10], g[11]};
        for (int k = 0; k < 3; k++) {
            g[6 + k] = c * u[k] + sn * v[k];
            g[9 + k] = -sn * u[k] + c * v[k];
        }
    }
    return s;
}

TEST(SceneAnalysis, CircularConeDrivesInPlaneOnly) {
    // A 10 degree cone about z: every ray is within 5 degrees of the x-y plane.
    const SceneTraits t = analyse_scene(test::subset_of_named("S64", {0, 30, 45, 90}));
    EXPECT_TRUE(t.drives[0]);  // views at 90 degrees look along x
    EXPECT_TRUE(t.drives[1]);  // views at 0 degrees look along y
    EXPECT_FALSE(t.drives[2]);
    EXPECT_TRUE(t.columns_share_in_plane_line);
    // Half a 10 degree cone, seen from views 45 degrees off the axes (the
    // in-plane fan adds up to 5 degrees): tan(5) / cos(45 + 5) at most.
    EXPECT_GT(t.largest_z_increment, 0.08);
    EXPECT_LT(t.largest_z_increment, std::tan(5.0 * M_PI / 180.0) / std::cos(50.0 * M_PI / 180.0));
}

TEST(SceneAnalysis, WideConeDrivesAlongZ) {
    // SOD 10 mm, detector 200 mm tall at 20 mm: the outer rows rise at
    // atan(100 / 20), far past 45 degrees, so z drives there.
    Scene s = test::subset_of_named("S64", {0});
    s.views = circular_cone_rows(10.0, 20.0, 4.0, 4.0, 1);
    s.detector = {50, 8};
    const SceneTraits t = analyse_scene(s);
    EXPECT_TRUE(t.drives[2]);
    EXPECT_FALSE(t.columns_share_in_plane_line);
}

TEST(SceneAnalysis, SteepConeTakesASmallerPlaneBlock) {
    // Rows 4 mm apart at 200 mm: the outer row centres (+-38 mm) rise at
    // atan(38 / 200) = 10.8 degrees, so z never drives; the detector faces
    // an axis at 0 degrees, so that axis's component is 200 mm for every
    // ray, and z moves 0.19 voxel per sampling plane on the outer rows: more
    // than one voxel over a block of 8 planes (7 x 0.19 = 1.33), under one
    // over a block of 4 (3 x 0.19 = 0.57; column_shared_blocks.h).
    Scene s = test::subset_of_named("S64", {0});
    s.views = circular_cone_rows(100.0, 200.0, 4.0, 4.0, 1);
    s.detector = {20, 8};
    const SceneTraits t = analyse_scene(s);
    EXPECT_FALSE(t.drives[2]);
    EXPECT_NEAR(t.largest_z_increment, 38.0 / 200.0, 1e-5);
    EXPECT_GT(t.largest_z_increment, column_shared_z_increment_limit(8));
    EXPECT_LT(t.largest_z_increment, column_shared_z_increment_limit(4));
    EXPECT_TRUE(t.columns_share_in_plane_line);
    // (Blocks of B planes span B - 1 increments: 5 x 0.19 = 0.95 < 0.99, 6 x 0.19 > 0.99.)
    EXPECT_EQ(largest_plane_block(t), 6);
    for (const Model model : {Model::gjp_lin, Model::gjp_spl}) {
        const Variant &v = find_variant({model, s});
        EXPECT_EQ(v.form, Form::column_shared);
        // The first of the ISA's list that admits it: the gather, first on
        // AVX2 and AVX-512 (gather, 8, 4; variants/CMakeLists.txt), which
        // admits every cone where z never drives.
        EXPECT_EQ(v.plane_block, 0) << v.name;
    }
}

TEST(SceneAnalysis, CountsRaySamples) {
    // P16 at 0 and 90 degrees: 16 x 16 rays of 1 mm, each along an axis
    // through all 16 planes of a 16^3 volume.
    EXPECT_EQ(count_ray_samples(test::subset_of_named("P16", {0, 90})), 2.0 * 16 * 16 * 16);
    // A detector twice as wide (pixel centres at x = +-0.5 ... +-15.5 mm):
    // the 16 columns over the volume and the 2 at x = +-8.5, exactly one
    // voxel outside the outer centres, where the clip (closed at -1 and N)
    // still samples the zero border; the other 14 miss.
    Scene wide = test::subset_of_named("P16", {0});
    wide.detector.cols = 32;
    EXPECT_EQ(count_ray_samples(wide), 18.0 * 16 * 16);
    // Cone beam with the source inside the volume at grid x = 3.5 looking
    // along +x: planes 4 .. 15 lie between the source and the detector.
    Scene cone = test::subset_of_named("S16", {0});
    cone.detector = {1, 1};
    cone.views = {{-4.0, 0.0, 0.0, 100.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0}};
    EXPECT_EQ(count_ray_samples(cone), 12.0);
}

TEST(SceneAnalysis, TiltedDetectorDoesNotShareColumns) {
    EXPECT_FALSE(analyse_scene(tilted_s64()).columns_share_in_plane_line);
}

TEST(Registry, PicksTheColumnSharedFormWhereTheSceneAllows) {
    for (const Model model : {Model::gjp_lin, Model::gjp_spl}) {
        EXPECT_EQ(find_variant({model, named_scene("S64")}).form, Form::column_shared);
        EXPECT_EQ(find_variant({model, named_scene("P64")}).form, Form::column_shared);
        EXPECT_EQ(find_variant({model, tilted_s64()}).form, Form::generic);
        EXPECT_EQ(find_variant({model, BeamKind::cone}).form, Form::generic);
    }
}

// The column-shared transpose adds blocks of columns at once; blocks of one
// parity are column_block + 1 columns apart (column_shared_blocks.h). S64:
// the source is 321.2 grid units from the bordered volume at the diagonal
// views (nearest), so columns must subtend asin(2.5 / 321.2) = 0.00778 rad,
// and neighbouring columns subtend 2 tan(5 deg) / 64 cos^2(5 deg) = 0.00271
// rad at the detector's edge: 3 columns.
TEST(SceneAnalysis, ColumnGapOfTheBenchmarkScene) {
    EXPECT_EQ(analyse_scene(named_scene("S64")).column_gap, 3);
    EXPECT_EQ(default_backprojector(Model::gjp_lin, named_scene("S64"), Backend::cpu).form, Form::column_shared);
}

// Eight times finer columns need 8 x 2.87 -> 23 columns: more than the
// blocks allow, so the transpose falls back to the generic (matched) form
// while the forward projector keeps the column-shared one.
TEST(Registry, FineDetectorTakesTheGenericTranspose) {
    Scene s = test::subset_of_named("S64", {0, 45, 90});
    s.detector.cols = 64 * 8;
    for (GeometryRow &g : s.views)
        for (int k = 6; k < 9; k++) g[size_t(k)] /= 8.0;
    EXPECT_EQ(analyse_scene(s).column_gap, 23);
    EXPECT_EQ(find_variant({Model::gjp_lin, s}).form, Form::column_shared);
    EXPECT_EQ(default_backprojector(Model::gjp_lin, s, Backend::cpu).form, Form::generic);
    // (The GJP transposes: the voxel-driven column-shared form's condition
    // does not involve the columns' spacing, and it runs this scene.)
    for (const Variant &v : builtin_variants(Direction::backward))
        if (v.form == Form::column_shared && v.beam == BeamKind::cone && v.model != Model::voxel_driven) {
            EXPECT_THROW(BackwardPlan(v, s), Error) << v.name;
        }
}

// Past 32 MiB of volume (a last-level cache) the column-shared transpose goes
// through the volume in chunks of planes, every view into a chunk in turn;
// below, view by view.
TEST(Registry, LargeVolumesTakeTheChunkedTranspose) {
    for (const char *name : {"S64", "S128", "S256"}) {
        const Scene s = test::subset_of_named(name, {0, 90});
        const Variant &b = find_variant({Model::gjp_lin, s, Backend::cpu, Direction::backward});
        EXPECT_EQ(b.form, Form::column_shared) << name << ": " << b.name;
        EXPECT_EQ(b.schedule == column_shared_chunks_schedule, std::string(name) == "S256") << name << ": " << b.name;
    }
    // SART's one-view updates keep the views-outer form (two passes in chunks
    // cost more than one view's pass).
    const Scene s = test::subset_of_named("S256", {0, 90});
    EXPECT_NE(default_backprojector(Model::gjp_lin, s, Backend::cpu, 1).schedule,
              std::string(column_shared_chunks_schedule));
    EXPECT_EQ(default_backprojector(Model::gjp_lin, s, Backend::cpu, 2).schedule,
              std::string(column_shared_chunks_schedule));
}

TEST(Registry, ColumnSharedFormRefusesOtherScenes) {
    const Scene s = tilted_s64();
    const Volume v = test::random_volume(s.volume.shape);
    for (const Variant &variant : builtin_variants()) {
        if (variant.form != Form::column_shared || variant.beam != BeamKind::cone) continue;
        try {
            forward(v, s, variant);
            ADD_FAILURE() << variant.name << " ran a scene outside its form";
        } catch (const Error &e) {
            EXPECT_TRUE(test::contains_ci(e.what(), "column_shared")) << e.what();
        }
    }
}

TEST(Registry, TiltedSceneStillMatchesTheReferenceThroughTheGenericForm) {
    const Scene s = tilted_s64();
    const Volume v = test::random_volume(s.volume.shape, 99u);
    for (const Model model : {Model::gjp_lin, Model::gjp_spl}) {
        const Agreement a = compare(reference_forward(v, s, model), forward(v, s, find_variant({model, s})), 1e-5);
        EXPECT_TRUE(a.pass) << model << ": " << a.summary();
    }
}

// ---- instruction sets -------------------------------------------------------

const std::string kAvx2 = halide_target_of_isa("avx2");
const std::string kAvx512 = halide_target_of_isa("avx512");

TEST(InstructionSets, EveryListedVariantRunsOnThisCpu) {
    for (const std::vector<Variant> *list : {&builtin_variants(), &builtin_variants(Direction::backward)})
        for (const Variant &v : *list) EXPECT_TRUE(cpu_runs_target(v.target)) << v.name << " " << v.target;
    EXPECT_EQ(instruction_set_of(kAvx2), Isa::avx2);
    EXPECT_EQ(instruction_set_of(kAvx512), Isa::avx512);
    EXPECT_EQ(instruction_set_of("x86-64-linux-sse41"), Isa::sse41);
}

TEST(InstructionSets, EachGjpVariantIsBuiltForEveryIsa) {
    // Every (model, beam, form, direction) of a GJP CPU variant exists for
    // SSE4.1, AVX2 and AVX-512, whether or not this CPU runs them all.
    std::map<std::string, std::set<Isa>> isas;
    for (const Variant &v : compiled_variants())
        if (v.backend == Backend::cpu && (v.model == Model::gjp_lin || v.model == Model::gjp_spl))
            isas[to_string(v.model) + " " + to_string(v.beam) + " " + to_string(v.form) + " " + to_string(v.direction)]
                .insert(v.isa);
    EXPECT_EQ(isas.size(), 2u * 2u * 2u * 2u);  // models x beams x forms x directions
    for (const auto &[kind, have] : isas) EXPECT_EQ(have, (std::set<Isa>{Isa::sse41, Isa::avx2, Isa::avx512})) << kind;
}

TEST(Registry, OpenClTakesTheScheduleOfItsDeviceKind) {
    // Each GJP model has two OpenCL forward variants, one per kind of device
    // (a GPU's one ray per work-item, a CPU device's vector of rays); the
    // pick is the one for the device the pipelines run on.
    if (!opencl_available()) GTEST_SKIP() << "no OpenCL device";
    int checked = 0;
    for (Model model : {Model::gjp_lin, Model::gjp_spl})
        for (BeamKind beam : {BeamKind::cone, BeamKind::parallel}) {
            std::set<bool> schedules;
            for (const Variant &v : builtin_variants())
                if (v.backend == Backend::opencl && v.model == model && v.beam == beam)
                    schedules.insert(v.schedule == opencl_cpu_device_schedule);
            if (schedules.size() < 2) continue;  // built without OpenCL
            const Variant &pick = find_variant({model, beam, Backend::opencl});
            EXPECT_EQ(pick.schedule == opencl_cpu_device_schedule, opencl_runs_on_a_cpu()) << pick.name;
            checked++;
        }
    if (checked == 0) GTEST_SKIP() << "built without the OpenCL variants";
    EXPECT_EQ(checked, 4);
}

TEST(Registry, OpenClCpuDeviceTakesTheColumnSharedFormWhereTheSceneAllowsIt) {
    // A CPU device's schedules come in both forms; on a scene whose columns
    // share their in-plane line (S64, circular about z) the pick there is the
    // column-shared one, on a tilted scene the generic one. A GPU keeps its
    // own schedule (the generic form) on either scene.
    if (!opencl_available()) GTEST_SKIP() << "no OpenCL device";
    const Scene circular = test::subset_of_named("S64", {5, 50, 95});
    const Scene tilted = test::tilted(circular, 5.0);
    ASSERT_TRUE(analyse_scene(circular).columns_share_in_plane_line);
    ASSERT_FALSE(analyse_scene(tilted).columns_share_in_plane_line);
    int checked = 0;
    for (Model model : {Model::gjp_lin, Model::gjp_spl}) {
        bool built = false;
        for (const Variant &v : builtin_variants())
            built |= v.backend == Backend::opencl && v.model == model && v.form == Form::column_shared;
        if (!built) continue;
        const Variant &on_circular = find_variant({model, circular, Backend::opencl});
        const Variant &on_tilted = find_variant({model, tilted, Backend::opencl});
        EXPECT_EQ(on_circular.schedule == opencl_cpu_device_schedule, opencl_runs_on_a_cpu()) << on_circular.name;
        EXPECT_EQ(on_circular.form, opencl_runs_on_a_cpu() ? Form::column_shared : Form::generic) << on_circular.name;
        EXPECT_EQ(on_tilted.form, Form::generic) << on_tilted.name;
        EXPECT_EQ(on_tilted.schedule == opencl_cpu_device_schedule, opencl_runs_on_a_cpu()) << on_tilted.name;
        checked++;
    }
    if (checked == 0) GTEST_SKIP() << "built without the OpenCL variants";
    EXPECT_EQ(checked, 2);
}

TEST(InstructionSets, PicksTheWidestIsaThisCpuRuns) {
    const Isa widest = widest_cpu_isa();
    EXPECT_EQ(widest, cpu_runs_target(kAvx512) ? Isa::avx512 : cpu_runs_target(kAvx2) ? Isa::avx2 : Isa::sse41);
    for (const Model model : {Model::gjp_lin, Model::gjp_spl}) {
        EXPECT_EQ(find_variant({model, BeamKind::cone}).isa, widest);
        EXPECT_EQ(find_variant({model, named_scene("S64")}).isa, widest);
        EXPECT_EQ(find_variant({model, named_scene("S64"), Backend::cpu, Direction::backward}).isa, widest);
    }
}

// A CPU without AVX-512, as Halide's runtime would see it: the check says no
// to AVX-512 code and what the CPU says to the rest (Halide's hook for this
// very purpose; tests/cli/portable.sh takes AVX2 away too, under qemu).
int no_avx512(int count, const uint64_t *features) {
    for (halide_target_feature_t f : {halide_target_feature_avx512, halide_target_feature_avx512_skylake})
        if (f / 64 < count && (features[f / 64] >> (f % 64)) & 1) return 0;
    return halide_default_can_use_target_features(count, features);
}

TEST(InstructionSets, RefusesCodeTheCpuCannotRun) {
    const bool cpu_has_avx2 = cpu_runs_target(kAvx2);
    const halide_can_use_target_features_t before = halide_set_custom_can_use_target_features(no_avx512);
    EXPECT_FALSE(cpu_runs_target(kAvx512));
    EXPECT_EQ(cpu_runs_target(kAvx2), cpu_has_avx2);  // the hook takes away AVX-512 only
    // A compiled AVX-512 variant, handed over anyway: a clear error, no SIGILL.
    const Scene s = named_scene("S64");
    int refused = 0;
    for (const Variant &v : compiled_variants()) {
        if (v.isa != Isa::avx512 || v.direction != Direction::forward || v.form != Form::generic || v.beam != s.beam)
            continue;
        try {
            check_variant_fits(v, s);
            ADD_FAILURE() << v.name << " passed the check on a CPU without AVX-512";
        } catch (const Error &e) {
            EXPECT_TRUE(test::contains_ci(e.what(), "avx512")) << e.what();
            EXPECT_TRUE(test::contains_ci(e.what(), "this CPU lacks")) << e.what();
            refused++;
        }
    }
    EXPECT_GE(refused, 2);  // gjp-lin and gjp-spl
    halide_set_custom_can_use_target_features(before);
}

}  // namespace
}  // namespace gjp
