// Bad input gets a gjp::Error whose message names the problem.
//
// What each message must mention (case-insensitive):
//   NaN in a geometry row (validate_scene, ForwardProjector)   "nan"
//   Inf in a geometry row                                      "inf" or "finite"
//   zero-length u vector                                       the word "u"
//   zero voxel count                                           "shape"/"size"/"voxel"/...
//   negative spacing                                           "spacing" or "voxel size"
//   volume shape != scene shape (ForwardProjector, forward)    the wrong extent "23"
//   11 numbers on line 2 (parse_geometry_text)                 "line 2" and the source name
//   the same through read_geometry_file                        "line 2" and the file's path
//   a geometry file that does not exist                        the file's path
//   unknown model or backend name (parse_kind)                 the name, and the names known
//   unknown scene name in named_scene                          the name
//   unknown geometry type in parse_beam_kind                   the type
//   a truncated .raw file in read_volume                       the path and a byte/value count
//   writing into a directory that does not exist               the path
//   OpenCL requested without a device (require_opencl)         "opencl"
#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <regex>
#include <string>
#include <vector>

#include <gmock/gmock.h>
#include <gtest/gtest.h>

#include "gjp/error.h"
#include "gjp/forward.h"
#include "gjp/image_io.h"
#include "gjp/opencl_devices.h"
#include "gjp/registry.h"
#include "gjp/scene.h"
#include "test_util.h"

namespace {

using namespace gjp;
using ::testing::HasSubstr;

// Runs f, expects a gjp::Error, returns its message ("" if none was thrown).
std::string error_of(const std::function<void()> &f) {
    try {
        f();
    } catch (const Error &e) {
        return e.what();
    } catch (const std::exception &e) {
        ADD_FAILURE() << "threw a non-gjp exception: " << e.what();
        return "";
    }
    ADD_FAILURE() << "no gjp::Error was thrown";
    return "";
}

bool mentions_any(const std::string &msg, std::initializer_list<const char *> words) {
    for (const char *w : words)
        if (test::contains_ci(msg, w)) return true;
    return false;
}

Scene good_scene() {
    return test::small_scene(BeamKind::cone);
}

std::string temp_path(const std::string &name) {
    return ::testing::TempDir() + "gjp_bad_input_" + name;
}

TEST(BadInput, GoodSceneValidates) {
    EXPECT_NO_THROW(validate_scene(good_scene()));
    EXPECT_NO_THROW(validate_scene(test::small_scene(BeamKind::parallel)));
}

TEST(BadInput, NaNInGeometryRow) {
    Scene s = good_scene();
    s.views[3][4] = std::nan("");
    const std::string msg = error_of([&] { validate_scene(s); });
    EXPECT_TRUE(test::contains_ci(msg, "nan")) << msg;
}

TEST(BadInput, NaNInGeometryRowThroughForwardProjector) {
    Scene s = good_scene();
    s.views[0][0] = std::nan("");
    const Volume v(s.volume.shape, 1.0f);
    const Variant &variant = find_variant({Model::gjp_lin, BeamKind::cone});
    const std::string msg = error_of([&] { ForwardProjector fp(variant, s, v); });
    EXPECT_TRUE(test::contains_ci(msg, "nan")) << msg;
}

TEST(BadInput, InfInGeometryRow) {
    Scene s = good_scene();
    s.views[5][10] = INFINITY;
    const std::string msg = error_of([&] { validate_scene(s); });
    EXPECT_TRUE(mentions_any(msg, {"inf", "finite"})) << msg;
}

TEST(BadInput, ZeroLengthU) {
    Scene s = good_scene();
    s.views[2][6] = s.views[2][7] = s.views[2][8] = 0.0;
    const std::string msg = error_of([&] { validate_scene(s); });
    EXPECT_TRUE(std::regex_search(msg, std::regex("\\bu\\b"))) << msg;
}

TEST(BadInput, ZeroShapeAndNegativeSpacing) {
    Scene s = good_scene();
    s.volume.shape[1] = 0;
    std::string msg = error_of([&] { validate_scene(s); });
    EXPECT_TRUE(mentions_any(msg, {"shape", "size", "voxel", "dimension", "extent"})) << msg;
    s = good_scene();
    s.volume.spacing[2] = -1.0;
    msg = error_of([&] { validate_scene(s); });
    EXPECT_TRUE(mentions_any(msg, {"spacing", "voxel size"})) << msg;
}

TEST(BadInput, VolumeShapeDoesNotMatchScene) {
    const Scene s = good_scene();  // 24 x 20 x 16
    const Volume v({23, 20, 16}, 1.0f);
    const Variant &variant = find_variant({Model::gjp_lin, BeamKind::cone});
    std::string msg = error_of([&] { ForwardProjector fp(variant, s, v); });
    EXPECT_THAT(msg, HasSubstr("23"));
    msg = error_of([&] { forward(v, s, variant); });
    EXPECT_THAT(msg, HasSubstr("23"));
}

TEST(BadInput, BeamOfVariantDoesNotMatchScene) {
    const Scene s = good_scene();  // cone
    const Volume v(s.volume.shape, 1.0f);
    const Variant &variant = find_variant({Model::gjp_lin, BeamKind::parallel});
    const std::string msg = error_of([&] { ForwardProjector fp(variant, s, v); });
    EXPECT_TRUE(mentions_any(msg, {"beam", "parallel", "cone"})) << msg;
}

const char *kTwelve = "1 2 3 4 5 6 7 8 9 10 11 12\n";
const char *kEleven = "1 2 3 4 5 6 7 8 9 10 11\n";

TEST(BadInput, GeometryTextWithElevenNumbers) {
    const std::string text = std::string(kTwelve) + kEleven;
    const std::string msg = error_of([&] { parse_geometry_text(text, "my_scan.geom"); });
    EXPECT_TRUE(test::contains_ci(msg, "line 2")) << msg;
    EXPECT_THAT(msg, HasSubstr("my_scan.geom"));
}

TEST(BadInput, GeometryLineNumbersCountCommentsAndBlanks) {
    const std::string text = std::string("# cone_vec\n\n") + kTwelve + kEleven;  // bad: line 4
    const std::string msg = error_of([&] { parse_geometry_text(text, "g.txt"); });
    EXPECT_TRUE(test::contains_ci(msg, "line 4")) << msg;
}

TEST(BadInput, GeometryTextParsesGoodLines) {
    const auto rows = parse_geometry_text(std::string("# comment\n") + kTwelve + "\n" + kTwelve, "ok");
    ASSERT_EQ(rows.size(), 2u);
    EXPECT_EQ(rows[1][11], 12.0);
}

TEST(BadInput, GeometryFileWithElevenNumbers) {
    const std::string path = temp_path("eleven.geom");
    {
        std::ofstream f(path);
        f << kTwelve << kEleven;
    }
    const std::string msg = error_of([&] { read_geometry_file(path); });
    EXPECT_TRUE(test::contains_ci(msg, "line 2")) << msg;
    EXPECT_THAT(msg, HasSubstr("eleven.geom"));
    std::remove(path.c_str());
}

TEST(BadInput, GeometryFileMissing) {
    const std::string path = temp_path("does_not_exist.geom");
    const std::string msg = error_of([&] { read_geometry_file(path); });
    EXPECT_THAT(msg, HasSubstr("does_not_exist.geom"));
}

TEST(BadInput, UnknownModel) {
    const std::string msg = error_of([&] { parse_kind<Model>("gjp-cubic"); });
    EXPECT_THAT(msg, HasSubstr("gjp-cubic"));
    EXPECT_THAT(msg, HasSubstr("gjp-lin")) << "the message should list what exists";
}

TEST(BadInput, UnknownBackend) {
    const std::string msg = error_of([&] { parse_kind<Backend>("cuda-x"); });
    EXPECT_THAT(msg, HasSubstr("cuda-x"));
}

TEST(BadInput, UnknownSceneName) {
    const std::string msg = error_of([&] { named_scene("banana"); });
    EXPECT_THAT(msg, HasSubstr("banana"));
}

TEST(BadInput, UnknownGeometryType) {
    const std::string msg = error_of([&] { parse_beam_kind("fanflat_vec"); });
    EXPECT_THAT(msg, HasSubstr("fanflat_vec"));
}

TEST(BadInput, TruncatedRawVolume) {
    const std::string path = temp_path("truncated.raw");
    {
        std::ofstream f(path, std::ios::binary);
        std::vector<float> data(100, 1.0f);  // 400 bytes; 5x5x5 needs 500
        f.write(reinterpret_cast<const char *>(data.data()), std::streamsize(data.size() * 4));
    }
    const std::string msg = error_of([&] { read_volume(path, {5, 5, 5}); });
    EXPECT_THAT(msg, HasSubstr("truncated.raw"));
    EXPECT_TRUE(mentions_any(msg, {"400", "500", "100", "125"})) << msg;
    std::remove(path.c_str());
}

TEST(BadInput, RawVolumeWithoutShape) {
    const std::string path = temp_path("noshape.raw");
    {
        std::ofstream f(path, std::ios::binary);
        const float x = 1.0f;
        f.write(reinterpret_cast<const char *>(&x), 4);
    }
    const std::string msg = error_of([&] { read_volume(path); });
    EXPECT_THAT(msg, HasSubstr("noshape.raw"));
    std::remove(path.c_str());
}

TEST(BadInput, WriteIntoMissingDirectory) {
    const Volume v({2, 2, 2}, 1.0f);
    const std::string path = "/nonexistent_gjp_dir_31337/out.raw";
    const std::string msg = error_of([&] { write_volume(path, v); });
    EXPECT_THAT(msg, HasSubstr("nonexistent_gjp_dir_31337"));
    const Projections p(1, 2, 2, 1.0f);
    const std::string msg2 = error_of([&] { write_projections("/nonexistent_gjp_dir_31337/p.tif", p); });
    EXPECT_THAT(msg2, HasSubstr("nonexistent_gjp_dir_31337"));
}

TEST(BadInput, RawRoundTripStillWorks) {  // the good path next to the bad ones
    const std::string path = temp_path("roundtrip.raw");
    Volume v({3, 4, 5});
    for (size_t i = 0; i < v.data.size(); i++) v.data[i] = float(i) * 0.5f;
    write_volume(path, v);
    const Volume back = read_volume(path, {3, 4, 5});
    EXPECT_EQ(back.shape, v.shape);
    EXPECT_EQ(back.data, v.data);
    std::remove(path.c_str());
}

TEST(BadInput, RequireOpenClWithoutDevice) {
    if (opencl_available()) {
        EXPECT_NO_THROW(require_opencl());
        GTEST_SKIP() << "an OpenCL device is present";
    }
    const std::string msg = error_of([&] { require_opencl(); });
    EXPECT_TRUE(test::contains_ci(msg, "opencl")) << msg;
}

}  // namespace
