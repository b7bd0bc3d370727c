// Scene files (runtime/src/scene_file.cpp): what they read, against the
// runtime's own scene constructors, and one test per error message.
#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <fstream>

#include "gjp/error.h"
#include "gjp/scene_file.h"
#include "test_util.h"

namespace gjp {
namespace {

using ::testing::HasSubstr;

const char *const kCircular =
    R"({"type": "circular_cone", "n_angles": 4, "source_origin_mm": 60, "source_detector_mm": 120, "pixel_size_mm": [3, 2.5]})";

// A valid scene with one part replaced (JSON text pieces).
std::string scene_json(
    const std::string &geometry = kCircular,
    const std::string &volume = R"({"shape": [24, 20, 16], "spacing": [0.9, 1.1, 1.3], "offset": [1.5, -2.0, 0.7]})",
    const std::string &extra = "") {
    return R"({"name": "t", "geometry": )" + geometry + R"(, "volume": )" + volume +
           R"(, "detector": {"rows": 20, "cols": 24})" + extra + "}";
}

std::string message_of(const std::string &text) {
    try {
        parse_scene_json(text, "scene.json");
    } catch (const Error &e) {
        return e.what();
    }
    return "(no error)";
}

TEST(SceneFile, CircularConeIsTheRuntimesCircularScan) {
    const SceneFile sf = parse_scene_json(scene_json(), "scene.json");
    const Scene expected = [] {
        Scene s = test::small_scene(BeamKind::cone);
        s.views = circular_cone_rows(60.0, 120.0, 3.0, 2.5, 4);
        return s;
    }();
    EXPECT_EQ(sf.scene.beam, BeamKind::cone);
    EXPECT_EQ(sf.scene.volume.shape, expected.volume.shape);
    EXPECT_EQ(sf.scene.volume.spacing, expected.volume.spacing);
    EXPECT_EQ(sf.scene.volume.offset, expected.volume.offset);
    EXPECT_EQ(sf.scene.detector.rows, 20);
    EXPECT_EQ(sf.scene.detector.cols, 24);
    ASSERT_EQ(sf.scene.views.size(), 4u);
    for (size_t k = 0; k < 4; k++) EXPECT_EQ(sf.scene.views[k], expected.views[k]);
    EXPECT_EQ(sf.model, Model::gjp_lin);
    EXPECT_EQ(sf.directions, std::vector<Direction>{Direction::forward});
    EXPECT_EQ(sf.targets, std::vector<std::string>{"host"});
}

TEST(SceneFile, ExampleS64IsTheBenchmarkScene) {
    const SceneFile sf = read_scene_file(std::string(GJP_SOURCE_DIR) + "/examples/scenes/S64.json");
    const Scene s64 = named_scene("S64");
    ASSERT_EQ(sf.scene.views.size(), s64.views.size());
    EXPECT_EQ(sf.scene.volume.shape, s64.volume.shape);
    for (size_t k = 0; k < s64.views.size(); k++)
        for (size_t i = 0; i < 12; i++) EXPECT_NEAR(sf.scene.views[k][i], s64.views[k][i], 1e-5) << k << " " << i;
}

TEST(SceneFile, InlineRowsParallelAndOptions) {
    const SceneFile sf = parse_scene_json(
        scene_json(
            R"({"type": "parallel3d_vec", "rows": [[0, 1, 0, 0, 0, 0, 1.6, 0, 0, 0, 0, 1.2]]})",
            R"({"shape": [8, 8, 8]})",
            R"(, "model": "gjp-spl", "directions": ["forward", "backward"], "targets": ["host-opencl", "host"])"),
        "scene.json");
    EXPECT_EQ(sf.scene.beam, BeamKind::parallel);
    EXPECT_EQ(sf.scene.views.at(0), (GeometryRow{0, 1, 0, 0, 0, 0, 1.6, 0, 0, 0, 0, 1.2}));
    EXPECT_EQ(sf.scene.volume.spacing, (std::array<double, 3>{1, 1, 1}));
    EXPECT_EQ(sf.model, Model::gjp_spl);
    EXPECT_EQ(sf.directions, (std::vector<Direction>{Direction::forward, Direction::backward}));
    EXPECT_EQ(sf.targets, (std::vector<std::string>{"host-opencl", "host"}));
}

TEST(SceneFile, GeometryFileRelativeToTheSceneFile) {
    const std::filesystem::path dir = std::filesystem::temp_directory_path() / "gjp-test-scene-file";
    std::filesystem::create_directories(dir);
    std::ofstream(dir / "views.txt") << "# src d u v\n0 -100 0  0 50 0  1 0 0  0 0 1\n";
    std::ofstream(dir / "scene.json") << scene_json(R"({"type": "cone_vec", "file": "views.txt"})");
    const SceneFile sf = read_scene_file((dir / "scene.json").string());
    EXPECT_EQ(sf.scene.views.at(0), (GeometryRow{0, -100, 0, 0, 50, 0, 1, 0, 0, 0, 0, 1}));
    std::filesystem::remove_all(dir);
}

// ---- one test per message -------------------------------------------------

TEST(SceneFileErrors, UnreadableFile) {
    try {
        read_scene_file("/nonexistent/scene.json");
        FAIL();
    } catch (const Error &e) {
        EXPECT_THAT(e.what(), HasSubstr("cannot open scene file '/nonexistent/scene.json'"));
    }
}

TEST(SceneFileErrors, NotJson) {
    EXPECT_THAT(message_of("{\"name\": "), HasSubstr("scene.json: not valid JSON"));
}

TEST(SceneFileErrors, NotAnObject) {
    EXPECT_THAT(message_of("[1, 2]"), HasSubstr("must be a JSON object, got array"));
}

TEST(SceneFileErrors, UnknownKey) {
    EXPECT_THAT(
        message_of(scene_json(
            R"({"type": "circular_cone", "n_angles": 4, "source_origin_mm": 60, "source_detector_mm": 120, "pixel_size_mm": [3, 2.5], "pixelsize": 1})")),
        HasSubstr("geometry.pixelsize: unknown key"));
}

TEST(SceneFileErrors, MissingKey) {
    EXPECT_THAT(message_of(R"({"volume": {"shape": [2, 2, 2]}, "detector": {"rows": 1, "cols": 1}})"),
                HasSubstr("missing required key \"geometry\""));
}

TEST(SceneFileErrors, UnknownGeometryType) {
    EXPECT_THAT(
        message_of(scene_json(R"({"type": "fan"})")),
        HasSubstr("geometry.type: 'fan' is not one of: circular_cone, circular_parallel, cone_vec, parallel3d_vec"));
}

TEST(SceneFileErrors, RowsAndFileBoth) {
    EXPECT_THAT(message_of(scene_json(R"({"type": "cone_vec", "rows": [], "file": "v.txt"})")),
                HasSubstr("either inline (\"rows\") or in a file (\"file\"), exactly one"));
}

TEST(SceneFileErrors, RowOfElevenNumbers) {
    EXPECT_THAT(message_of(scene_json(R"({"type": "cone_vec", "rows": [[0, -100, 0, 0, 50, 0, 1, 0, 0, 0, 0]]})")),
                HasSubstr("geometry.rows[0]: must be an array of 12 numbers"));
}

TEST(SceneFileErrors, NoRows) {
    EXPECT_THAT(message_of(scene_json(R"({"type": "cone_vec", "rows": []})")),
                HasSubstr("geometry.rows: must be a non-empty array"));
}

TEST(SceneFileErrors, NotANumber) {
    EXPECT_THAT(message_of(scene_json(R"({"type": "cone_vec", "rows": [[0, -100, "0", 0, 50, 0, 1, 0, 0, 0, 0, 1]]})")),
                HasSubstr("geometry.rows[0][2]: must be a number, got string"));
}

TEST(SceneFileErrors, NotFinite) {
    // JSON has no NaN or Inf; a number past the double range is refused by the reader.
    EXPECT_THAT(message_of(scene_json(R"({"type": "cone_vec", "rows": [[0, -1e999, 0, 0, 50, 0, 1, 0, 0, 0, 0, 1]]})")),
                HasSubstr("not valid JSON: [json.exception.out_of_range.406] number overflow parsing '-1e999'"));
}

TEST(SceneFileErrors, ShapeNotPositiveInteger) {
    EXPECT_THAT(message_of(scene_json(kCircular, R"({"shape": [24, 20, 0]})")),
                HasSubstr("volume.shape[2]: must be a positive integer, got 0"));
}

TEST(SceneFileErrors, FractionalAngleCount) {
    EXPECT_THAT(
        message_of(scene_json(
            R"({"type": "circular_cone", "n_angles": 4.5, "source_origin_mm": 60, "source_detector_mm": 120, "pixel_size_mm": [3, 2.5]})")),
        HasSubstr("geometry.n_angles: must be a positive integer, got 4.5"));
}

TEST(SceneFileErrors, NegativeSpacing) {
    EXPECT_THAT(message_of(scene_json(kCircular, R"({"shape": [4, 4, 4], "spacing": [1, -1, 1]})")),
                HasSubstr("volume.spacing[1]: must be positive, got -1"));
}

TEST(SceneFileErrors, WrongArrayLength) {
    EXPECT_THAT(message_of(scene_json(kCircular, R"({"shape": [4, 4]})")),
                HasSubstr("volume.shape: must be an array of 3 numbers"));
}

TEST(SceneFileErrors, NameNotAString) {
    EXPECT_THAT(message_of(R"({"name": 5})"), HasSubstr("name: must be a string, got number"));
}

TEST(SceneFileErrors, UnknownModel) {
    EXPECT_THAT(message_of(scene_json(kCircular, R"({"shape": [4, 4, 4]})", R"(, "model": "siddon")")),
                HasSubstr("model: 'siddon' is not one of: gjp-lin, gjp-spl"));
}

TEST(SceneFileErrors, TargetListedTwice) {
    EXPECT_THAT(message_of(scene_json(kCircular, R"({"shape": [4, 4, 4]})", R"(, "targets": ["host", "host"])")),
                HasSubstr("targets: 'host' is listed twice"));
}

TEST(SceneFileErrors, EmptyDirections) {
    EXPECT_THAT(message_of(scene_json(kCircular, R"({"shape": [4, 4, 4]})", R"(, "directions": [])")),
                HasSubstr("directions: must be a non-empty array of strings"));
}

TEST(SceneFileErrors, MissingGeometryFile) {
    EXPECT_THAT(message_of(scene_json(R"({"type": "cone_vec", "file": "/nonexistent/views.txt"})")),
                HasSubstr("cannot open geometry file '/nonexistent/views.txt'"));
}

TEST(SceneFileErrors, DegenerateSceneFromValidateScene) {
    // Zero-length u: the scene's own check (validate_scene), prefixed with the file.
    EXPECT_THAT(message_of(scene_json(R"({"type": "cone_vec", "rows": [[0, -100, 0, 0, 50, 0, 0, 0, 0, 0, 0, 1]]})")),
                HasSubstr("scene.json: projection 0: zero-length u"));
}

}  // namespace
}  // namespace gjp
