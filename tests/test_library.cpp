// Libraries compiled for a scene (tools/gjp/variant_compiler.h,
// scene_compiler.h) and loaded at run time (gjp/library_loader.h): they agree
// with the built-in generic variant, and the loader refuses what does not fit.
// Each compile is one generator run (a few seconds): three in all.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <HalideRuntime.h>
#include <unistd.h>

#include <filesystem>
#include <fstream>

#include "gjp/error.h"
#include "gjp/forward.h"
#include "gjp/library_loader.h"
#include "gjp/scene_analysis.h"
#include "scene_compiler.h"
#include "test_util.h"

namespace fs = std::filesystem;

namespace gjp {
namespace {

using ::testing::HasSubstr;

const fs::path &work_dir() {
    static const fs::path dir = [] {
        const fs::path d = fs::temp_directory_path() / ("gjp-test-library-" + std::to_string(::getpid()));
        fs::create_directories(d);
        return d;
    }();
    return dir;
}

// The compiled libraries go when the suite ends.
struct RemoveWorkDir : ::testing::Environment {
    void TearDown() override { fs::remove_all(work_dir()); }
};
const auto *const remove_work_dir = ::testing::AddGlobalTestEnvironment(new RemoveWorkDir);

SceneFile small_cone_file() {
    SceneFile sf;
    sf.scene = test::small_scene(BeamKind::cone);
    return sf;
}

// The small cone scene's own projector: column-shared, driving axes x and y.
const std::string &specialised_dir() {
    static const std::string dir = [] {
        const VariantRequest r =
            scene_variant_request(small_cone_file(), "host", "/nonexistent/tuned.json", "test_small_cone_specialised");
        return compile_variant(r, (work_dir() / "specialised").string()).dir;
    }();
    return dir;
}

// The generic form with z's driving code left out.
const std::string &generic_xy_dir() {
    static const std::string dir = [] {
        VariantRequest r;
        r.function_name = "test_generic_xy";
        r.params = {{"kernel", "lin"}, {"beam", "cone"}, {"driving_axes", "xy"}};
        return compile_variant(r, (work_dir() / "generic_xy").string()).dir;
    }();
    return dir;
}

std::string fit_error(const Variant &v, const Scene &s) {
    try {
        check_variant_fits(v, s);
    } catch (const Error &e) {
        return e.what();
    }
    return "(fits)";
}

template <typename F>
std::string error_of(F f) {
    try {
        f();
    } catch (const Error &e) {
        return e.what();
    }
    return "(no error)";
}

TEST(Library, SceneCompileChoosesWhatTheSceneNeeds) {
    const VariantRequest r = scene_variant_request(small_cone_file(), "host", "/nonexistent/tuned.json");
    EXPECT_EQ(r.params.at("beam"), "cone");
    EXPECT_EQ(r.params.at("column_shared"), "true");  // circular scan: rows step along z
    EXPECT_EQ(r.params.at("driving_axes"), "xy");     // 5-degree cone: z never drives
    // The z interpolation of the built-in the runtime picks for the scene
    // on this CPU (the build puts each ISA's fastest first).
    const Variant &pick = find_variant({Model::gjp_lin, small_cone_file().scene, Backend::cpu});
    ASSERT_EQ(pick.form, Form::column_shared) << pick.name;
    EXPECT_EQ(r.params.at("plane_block"), std::to_string(pick.plane_block)) << pick.name;
    EXPECT_EQ(r.target, "host");  // no large_buffers, no OpenCL
    SceneFile big = small_cone_file();
    big.scene.volume.shape = {1300, 1300, 1300};  // 8.2 GiB with its border
    EXPECT_EQ(scene_variant_request(big, "host-opencl", "/nonexistent/tuned.json").target, "host-opencl-large_buffers");
    // 64-bit indexing: the largest block the scene admits (the gather's
    // instructions take 32-bit indices).
    const VariantRequest large = scene_variant_request(big, "host", "/nonexistent/tuned.json");
    EXPECT_EQ(large.target, "host-large_buffers");
    EXPECT_EQ(large.params.at("plane_block"), std::to_string(largest_plane_block(analyse_scene(big.scene))));
}

TEST(Library, SceneCompileTakesTheColumnSharedTransposeOnlyWhereTheRuntimeRunsIt) {
    // The small cone: its columns' in-plane lines part quickly, the transpose's
    // blocks of columns run in parallel.
    const SceneFile coarse = small_cone_file();
    ASSERT_TRUE(column_shared_transpose_runs(analyse_scene(coarse.scene)));
    EXPECT_EQ(scene_backprojector_request(coarse, "host").params.at("column_shared"), "true");
    // The same scan with detector pixels a tenth as wide: columns stay within
    // 2 voxels of each other over more than a block of columns, so the
    // registry refuses the column-shared transpose there, and the library
    // must be the generic one (the forward form still shares its columns).
    SceneFile fine = coarse;
    fine.scene.detector.cols *= 10;
    fine.scene.views = circular_cone_rows(60.0, 120.0, 0.3, 1.0, 12);
    const SceneTraits traits = analyse_scene(fine.scene);
    ASSERT_TRUE(traits.columns_share_in_plane_line);
    ASSERT_FALSE(column_shared_transpose_runs(traits)) << "column gap " << traits.column_gap;
    EXPECT_EQ(scene_backprojector_request(fine, "host").params.at("column_shared"), "false");
    EXPECT_EQ(scene_variant_request(fine, "host", "/nonexistent/tuned.json").params.at("column_shared"), "true");
}

TEST(Library, TunedScheduleOfTheScenesClass) {
    const fs::path tuned = work_dir() / "tuned.json";
    // Entries are keyed by instruction set: host is avx2 or avx512 (whichever
    // this CPU has), never the other's, and never opencl's.
    std::ofstream(tuned) << R"({"schedules": [
        {"scene_class": "cone/generic", "target": "avx2", "model": "gjp-lin", "params": {"vector_width": "4"}, "autoscheduler": ""},
        {"scene_class": "cone/column_shared", "target": "opencl", "model": "gjp-lin", "params": {"vector_width": "32"}, "autoscheduler": ""},
        {"scene_class": "cone/column_shared", "target": "avx2", "model": "gjp-lin", "params": {"vector_width": "8"}, "autoscheduler": ""},
        {"scene_class": "cone/column_shared", "target": "avx512", "model": "gjp-lin", "params": {"vector_width": "8"}, "autoscheduler": ""}]})";
    const VariantRequest r = scene_variant_request(small_cone_file(), "host", tuned.string());
    EXPECT_EQ(r.params.at("vector_width"), "8");
    EXPECT_EQ(r.describe.at("scene_class"), "cone/column_shared");
}

TEST(Library, SpecialisedRoundTripAgreesWithTheBuiltInGenericVariant) {
    const Variant &v = load_library(specialised_dir());
    EXPECT_EQ(v.form, Form::column_shared);
    EXPECT_EQ(v.model, Model::gjp_lin);
    EXPECT_EQ(v.may_drive, (std::array<bool, 3>{true, true, false}));
    const Scene scene = test::small_scene(BeamKind::cone);
    const Volume volume = test::random_volume(scene.volume.shape);
    const Projections built_in = forward(volume, scene, find_variant({Model::gjp_lin, BeamKind::cone}));
    const Projections loaded = forward(volume, scene, v);
    EXPECT_LT(test::rel_l2(built_in, loaded), 1e-6);
    EXPECT_EQ(&load_library(specialised_dir()), &v);  // loaded once
}

TEST(Library, DrivingAxesLeftOutAgreeWhereTheyNeverDrive) {
    const Variant &v = load_library(generic_xy_dir());
    EXPECT_EQ(v.form, Form::generic);
    const Scene scene = test::small_scene(BeamKind::cone);
    ASSERT_FALSE(analyse_scene(scene).drives[2]);
    const Volume volume = test::random_volume(scene.volume.shape, 7u);
    EXPECT_LT(
        test::rel_l2(forward(volume, scene, find_variant({Model::gjp_lin, BeamKind::cone})), forward(volume, scene, v)),
        1e-6);
}

TEST(LibraryRefuses, WrongBeam) {
    EXPECT_THAT(fit_error(load_library(specialised_dir()), test::small_scene(BeamKind::parallel)),
                HasSubstr("projects cone_vec geometry but the scene is parallel3d_vec"));
}

TEST(LibraryRefuses, ColumnSharedFormOnATiltedDetector) {
    Scene s = test::small_scene(BeamKind::cone);
    for (GeometryRow &g : s.views) g[9] = 0.5, g[11] = 2.4;  // v no longer parallel to z
    ASSERT_FALSE(analyse_scene(s).columns_share_in_plane_line);
    EXPECT_THAT(fit_error(load_library(specialised_dir()), s), HasSubstr("column_shared form) cannot run this scene"));
}

TEST(LibraryRefuses, DrivingAxisLeftOutButPresent) {
    Scene s = test::small_scene(BeamKind::cone);
    // Looking along z, the rows stepping mostly along z too (a steeply
    // tilted detector), so that z stays the pipelines' z (scene.h).
    s.views = {{0, 0, -100, 0, 0, 60, 3, 0, 0, 0, 0.5, 2.5}};
    ASSERT_TRUE(pipeline_axes(s).is_identity());
    ASSERT_TRUE(analyse_scene(s).drives[2]);
    EXPECT_THAT(fit_error(load_library(generic_xy_dir()), s),
                HasSubstr("compiled without driving axis z, but z drives some ray of this scene"));
}

TEST(LibraryRefuses, VolumeOverItsIndexingLimit) {
    Scene s = test::small_scene(BeamKind::cone);
    s.volume.shape = {1300, 1300, 1300};
    EXPECT_THAT(fit_error(load_library(generic_xy_dir()), s), HasSubstr("built without large_buffers"));
}

TEST(LibraryRefuses, MissingDirectoryAndManifest) {
    EXPECT_THAT(error_of([] { load_library("/nonexistent/library"); }), HasSubstr("does not exist"));
    const fs::path empty = work_dir() / "empty";
    fs::create_directories(empty);
    EXPECT_THAT(error_of([&] { load_library(empty.string()); }), HasSubstr("no manifest"));
}

TEST(LibraryRefuses, CorruptManifest) {
    const fs::path dir = work_dir() / "corrupt";
    fs::create_directories(dir);
    std::ofstream(dir / "manifest.json") << "{\"gjp_manifest\": 1, \"function_name\": ";
    EXPECT_THAT(error_of([&] { load_library(dir.string()); }), HasSubstr("is not valid JSON"));
    std::ofstream(dir / "manifest.json") << R"({"gjp_manifest": 99, "function_name": "f"})";
    EXPECT_THAT(error_of([&] { load_library(dir.string()); }), HasSubstr("has version 99"));
}

TEST(LibraryRefuses, MissingSymbols) {
    const fs::path dir = work_dir() / "renamed";
    fs::create_directories(dir);
    fs::copy_file(fs::path(specialised_dir()) / "libtest_small_cone_specialised.so", dir / "lib.so",
                  fs::copy_options::overwrite_existing);
    std::ofstream(dir / "manifest.json")
        << R"({"gjp_manifest": 1, "function_name": "other", "shared_library": "lib.so"})";
    EXPECT_THAT(error_of([&] { load_library(dir.string()); }), HasSubstr("has no other_argv or other_metadata"));
}

TEST(LibraryRefuses, NotASharedLibrary) {
    const fs::path dir = work_dir() / "text";
    fs::create_directories(dir);
    std::ofstream(dir / "lib.so") << "not an ELF file";
    std::ofstream(dir / "manifest.json") << R"({"gjp_manifest": 1, "function_name": "f", "shared_library": "lib.so"})";
    EXPECT_THAT(error_of([&] { load_library(dir.string()); }), HasSubstr("cannot load"));
}

// A pipeline whose volume is 2-D: what the runtime passes does not fit it.
const halide_filter_metadata_t *mismatched_metadata() {
    static halide_filter_argument_t args[6] = {};
    static const char *names[6] = {"volume", "geometry", "voxel_size_x", "voxel_size_y", "voxel_size_z", "projection"};
    static const int kinds[6] = {1, 1, 0, 0, 0, 2}, dims[6] = {2, 2, 0, 0, 0, 3};
    for (int i = 0; i < 6; i++) {
        args[i].name = names[i];
        args[i].kind = kinds[i];
        args[i].dimensions = dims[i];
        args[i].type = halide_type_t(halide_type_float, 32);
    }
    static halide_filter_metadata_t md = {};
    md.version = 1;
    md.num_arguments = 6;
    md.arguments = args;
    md.target = "x86-64-linux";
    md.name = "mismatched";
    return &md;
}
int never_called(void **) {
    return -1;
}

TEST(LibraryRefuses, MismatchedArguments) {
    const std::string manifest = (fs::path(specialised_dir()) / "manifest.json").string();
    EXPECT_THAT(error_of([&] { linked_variant(manifest, never_called, mismatched_metadata); }),
                HasSubstr("argument 'volume' is kind 1 with 2 dimensions"));
}

TEST(LibraryCompile, GeneratorFailureLeavesNoManifest) {
    VariantRequest r;
    r.function_name = "test_bad_axes";
    r.params = {{"driving_axes", "xw"}};
    const fs::path dir = work_dir() / "bad";
    EXPECT_THAT(error_of([&] { compile_variant(r, dir.string()); }), HasSubstr("'w' is not x, y or z"));
    EXPECT_FALSE(fs::exists(dir / "manifest.json"));
    r.function_name = "9 lives";
    EXPECT_THAT(error_of([&] { compile_variant(r, dir.string()); }), HasSubstr("is not a C identifier"));
}

}  // namespace
}  // namespace gjp
