// The conventions of docs/conventions.md, pinned down by values derived here from its
// formulas alone: a single bright voxel must appear where the geometry puts
// it (signs, axis order, row/column order, the offset), and the scene helpers
// must produce exactly the conventions' rows, pixel centres and grid coordinates.
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "algorithm1.h"
#include "gjp/error.h"
#include "gjp/forward.h"
#include "test_util.h"

namespace {

using namespace gjp;
using namespace test::vec3;
using test::rel_l2;
const double kPi = std::acos(-1.0);

// docs/conventions.md: circular cone, angle t.
GeometryRow design_cone_row(double t, double sod, double sdd, double du, double dv) {
    const double odd = sdd - sod;
    return {std::sin(t) * sod,
            -std::cos(t) * sod,
            0,
            -std::sin(t) * odd,
            std::cos(t) * odd,
            0,
            std::cos(t) * du,
            std::sin(t) * du,
            0,
            0,
            0,
            dv};
}
// scene.h: parallel beam in the cone's frame.
GeometryRow design_parallel_row(double t, double du, double dv) {
    return {-std::sin(t), std::cos(t), 0, 0, 0, 0, std::cos(t) * du, std::sin(t) * du, 0, 0, 0, dv};
}

// 9 x 9 x 9 voxels of 1.0 x 0.8 x 1.2 mm centred at (1.5, -2, 0.8) mm; the
// bright voxel (6, 2, 5) has its centre at (3.5, -3.6, 2.0) mm.
VolumeGrid one_voxel_grid() {
    VolumeGrid g;
    g.shape = {9, 9, 9};
    g.spacing = {1.0, 0.8, 1.2};
    g.offset = {1.5, -2.0, 0.8};
    return g;
}
const Vec3 kBrightCentre{3.5, -3.6, 2.0};

Volume one_voxel_volume() {
    Volume v(one_voxel_grid().shape, 0.0f);
    v.at(6, 2, 5) = 1.0f;
    return v;
}

const std::vector<double> kAngles{0.0, 37.0, 90.0, 200.0, 311.0};

// 31 rows x 41 columns (unequal, so that a row/column swap shows).
Scene one_voxel_scene(BeamKind beam) {
    Scene s;
    s.name = "one-voxel";
    s.beam = beam;
    s.volume = one_voxel_grid();
    s.detector.rows = 31;
    s.detector.cols = 41;
    for (double deg : kAngles) {
        const double t = deg * kPi / 180.0;
        s.views.push_back(beam == BeamKind::cone ? design_cone_row(t, 50.0, 100.0, 1.0, 0.5)
                                                 : design_parallel_row(t, 0.5, 0.45));
    }
    return s;
}

// Where the point c lands on the detector of view g: (row, col), continuous.
std::array<double, 2> predicted_pixel(const Scene &s, const GeometryRow &g, Vec3 c) {
    const Vec3 first{g[0], g[1], g[2]}, d{g[3], g[4], g[5]}, u{g[6], g[7], g[8]}, v{g[9], g[10], g[11]};
    const Vec3 n = cross(u, v);
    Vec3 x{};
    if (s.beam == BeamKind::cone) {  // the line source -> c meets the plane
        const double t = dot(sub(d, first), n) / dot(sub(c, first), n);
        for (int k = 0; k < 3; k++) x[k] = first[k] + t * (c[k] - first[k]);
    } else {  // c moved along the beam direction onto the plane
        const double t = dot(sub(d, c), n) / dot(first, n);
        for (int k = 0; k < 3; k++) x[k] = c[k] + t * first[k];
    }
    // x - d = a u + b v (u, v need not be orthogonal): 2x2 normal equations.
    const Vec3 w = sub(x, d);
    const double uu = dot(u, u), uv = dot(u, v), vv = dot(v, v), wu = dot(w, u), wv = dot(w, v);
    const double det = uu * vv - uv * uv;
    const double a = (wu * vv - wv * uv) / det, b = (wv * uu - wu * uv) / det;
    return {b + (double(s.detector.rows) - 1.0) / 2.0, a + (double(s.detector.cols) - 1.0) / 2.0};
}

// The pencil-beam models (Siddon's lengths: a box footprint, no interpolation).
bool is_pencil_model(Model model) {
    return model == Model::pencil || model == Model::pencil_2x2;
}

// peaked: the footprint has one maximum near the projected centre (GJP's
// interpolation kernels). A pencil beam's footprint of a voxel is flat-topped
// (each ray's chord through the cube: here about 2.7 rows wide), so its
// brightest pixel is any of the plateau's, decided by rounding; there only
// the centroid is checked.
void check_bright_voxel(const Projections &p, const Scene &s, const std::string &who, bool peaked = true) {
    for (int64_t k = 0; k < s.n_angles(); k++) {
        SCOPED_TRACE(who + ", angle " + std::to_string(kAngles[size_t(k)]) + " degrees");
        int64_t best_r = -1, best_c = -1;
        double best = -1.0, sum = 0.0, sum_r = 0.0, sum_c = 0.0;
        for (int64_t r = 0; r < p.rows; r++)
            for (int64_t c = 0; c < p.cols; c++) {
                const double x = p.at(k, r, c);
                if (x > best) best = x, best_r = r, best_c = c;
                sum += x, sum_r += x * double(r), sum_c += x * double(c);
            }
        ASSERT_GT(best, 0.0) << "the voxel is not seen at all";
        const auto want = predicted_pixel(s, s.views[size_t(k)], kBrightCentre);
        // The footprint is ~2 pixels wide: the brightest pixel is the nearest
        // one or its neighbour, and the footprint's centroid is within a
        // fraction of a pixel of the projected centre.
        if (peaked) {
            EXPECT_LE(std::abs(double(best_r) - want[0]), 1.0) << "row: got " << best_r << ", predicted " << want[0];
            EXPECT_LE(std::abs(double(best_c) - want[1]), 1.0) << "col: got " << best_c << ", predicted " << want[1];
        }
        EXPECT_NEAR(sum_r / sum, want[0], 0.3) << "row centroid";
        EXPECT_NEAR(sum_c / sum, want[1], 0.3) << "col centroid";
    }
}

TEST(Conventions, PredictionIsInsideTheDetector) {
    for (BeamKind beam : {BeamKind::cone, BeamKind::parallel}) {
        const Scene s = one_voxel_scene(beam);
        for (const GeometryRow &g : s.views) {
            const auto want = predicted_pixel(s, g, kBrightCentre);
            EXPECT_GT(want[0], 3.0);
            EXPECT_LT(want[0], double(s.detector.rows) - 4.0);
            EXPECT_GT(want[1], 3.0);
            EXPECT_LT(want[1], double(s.detector.cols) - 4.0);
        }
    }
}

TEST(Conventions, ReferenceSeesTheVoxelWhereTheGeometryPutsIt) {
    for (BeamKind beam : {BeamKind::cone, BeamKind::parallel}) {
        const Scene s = one_voxel_scene(beam);
        check_bright_voxel(reference_forward(one_voxel_volume(), s, Model::gjp_lin), s,
                           std::string("reference ") + to_string(beam));
    }
}

class VariantConventions : public ::testing::TestWithParam<Variant> {};

TEST_P(VariantConventions, SeesTheVoxelWhereTheGeometryPutsIt) {
    const Variant &v = GetParam();
    if (v.backend == Backend::opencl && !opencl_available()) GTEST_SKIP() << "no OpenCL device";
    const Scene s = one_voxel_scene(v.beam);
    check_bright_voxel(forward(one_voxel_volume(), s, v), s, v.name, !is_pencil_model(v.model));
}

INSTANTIATE_TEST_SUITE_P(Builtin, VariantConventions, ::testing::ValuesIn(builtin_variants()),
                         [](const ::testing::TestParamInfo<Variant> &info) {
                             return test::param_name(info.param.name);
                         });

// ---- ties of the driving axis go to the lowest index --------------------
// Parallel beam on isotropic voxels: a direction like (1, 1, 0.3) ties
// exactly, in float as in double (the grid conversion divides by 1). The tie
// rule decides which planes are sampled, and the two choices differ by far
// more than the tolerance (checked here, so the test can fail).
Scene tie_scene(Vec3 dir) {
    Scene s;
    s.name = "tie";
    s.beam = BeamKind::parallel;
    s.volume.shape = {12, 10, 8};
    s.volume.spacing = {1.0, 1.0, 1.0};
    s.volume.offset = {0.0, 0.0, 0.0};
    s.detector.rows = 5;
    s.detector.cols = 5;
    const double len = std::sqrt(dot(dir, dir));
    const Vec3 n{dir[0] / len, dir[1] / len, dir[2] / len};
    const Vec3 helper = std::abs(n[2]) < 0.9 ? Vec3{0, 0, 1} : Vec3{1, 0, 0};
    Vec3 e1 = cross(n, helper);
    const double l1 = std::sqrt(dot(e1, e1));
    e1 = {e1[0] / l1, e1[1] / l1, e1[2] / l1};
    const Vec3 e2 = cross(n, e1);
    const double pitch = 0.7;
    s.views.push_back({dir[0], dir[1], dir[2], 0.13, -0.21, 0.17, pitch * e1[0], pitch * e1[1], pitch * e1[2],
                       pitch * e2[0], pitch * e2[1], pitch * e2[2]});
    return s;
}

struct Tie {
    std::string what;
    Vec3 tied, lower_wins_nudge, upper_wins_nudge;
};
const std::vector<Tie> kTies{
    {"x = y", {1, 1, 0.3}, {1 + 1e-9, 1, 0.3}, {1, 1 + 1e-9, 0.3}},
    {"x = z", {-1, 0.2, 1}, {-1 - 1e-9, 0.2, 1}, {-1, 0.2, 1 + 1e-9}},
    {"y = z", {0.35, -1, -1}, {0.35, -1 - 1e-9, -1}, {0.35, -1, -1 - 1e-9}},
};

void check_ties(const Variant *variant, Model model) {
    const Volume vol = test::random_volume({12, 10, 8}, 777u);
    for (const Tie &t : kTies) {
        SCOPED_TRACE(t.what);
        const Projections lower = reference_forward(vol, tie_scene(t.lower_wins_nudge), model);
        const Projections upper = reference_forward(vol, tie_scene(t.upper_wins_nudge), model);
        ASSERT_GT(rel_l2(lower, upper), 1e-3) << "the two driving axes must be told apart";
        const Scene s = tie_scene(t.tied);
        if (variant && !test::can_run(*variant, s)) {
            // A tie with z is outside the column-shared form: it must refuse.
            EXPECT_THROW(forward(vol, s, *variant), gjp::Error) << variant->name;
            continue;
        }
        const Projections got = variant ? forward(vol, s, *variant) : reference_forward(vol, s, model);
        EXPECT_LE(rel_l2(lower, got), 1e-5)
            << (variant ? variant->name : "reference") << ": the tie did not go to the lower axis";
    }
}

TEST(Conventions, ReferenceBreaksTiesToTheLowestAxis) {
    check_ties(nullptr, Model::gjp_lin);
    check_ties(nullptr, Model::gjp_spl);
}

// Exact ties are set up with parallel beams (a cone's float geometry rounds
// pixel - source, so its ties are not exact).
class ParallelVariantConventions : public ::testing::TestWithParam<Variant> {};
TEST_P(ParallelVariantConventions, BreaksTiesToTheLowestAxis) {
    const Variant &v = GetParam();
    if (v.backend == Backend::opencl && !opencl_available()) GTEST_SKIP() << "no OpenCL device";
    if (!test::reference_knows(v.model)) GTEST_SKIP() << "no reference for " << v.model;
    check_ties(&v, v.model);
}
INSTANTIATE_TEST_SUITE_P(Builtin, ParallelVariantConventions,
                         ::testing::ValuesIn(test::variants_of(BeamKind::parallel)),
                         [](const ::testing::TestParamInfo<Variant> &info) {
                             return test::param_name(info.param.name);
                         });

// ---- the scene helpers against the conventions' formulas ---------------------
TEST(SceneHelpers, CircularConeRowsFollowDesign) {
    const double sod = 300.0, sdd = 700.0, du = 1.3, dv = 0.7;
    const auto rows = circular_cone_rows(sod, sdd, du, dv, 8, 360.0);
    ASSERT_EQ(rows.size(), 8u);
    for (size_t k = 0; k < rows.size(); k++) {
        const GeometryRow want = design_cone_row(double(k) * 2.0 * kPi / 8.0, sod, sdd, du, dv);
        for (int j = 0; j < 12; j++) EXPECT_NEAR(rows[k][j], want[j], 1e-9) << "view " << k << " entry " << j;
    }
    const auto half = circular_cone_rows(sod, sdd, du, dv, 4, 180.0);  // t_k = k * 45 degrees
    ASSERT_EQ(half.size(), 4u);
    const GeometryRow want = design_cone_row(3.0 * kPi / 4.0, sod, sdd, du, dv);
    for (int j = 0; j < 12; j++) EXPECT_NEAR(half[3][j], want[j], 1e-9) << "entry " << j;
}

TEST(SceneHelpers, CircularParallelRowsFollowSceneH) {
    const auto rows = circular_parallel_rows(0.9, 1.1, 6, 360.0);
    ASSERT_EQ(rows.size(), 6u);
    for (size_t k = 0; k < rows.size(); k++) {
        const GeometryRow want = design_parallel_row(double(k) * 2.0 * kPi / 6.0, 0.9, 1.1);
        for (int j = 0; j < 12; j++) {
            if (j < 3) {  // the beam direction: only its direction matters
                const double len = std::hypot(rows[k][0], rows[k][1], rows[k][2]);
                EXPECT_NEAR(rows[k][j] / len, want[j], 1e-9) << "view " << k << " entry " << j;
            } else {
                EXPECT_NEAR(rows[k][j], want[j], 1e-9) << "view " << k << " entry " << j;
            }
        }
    }
}

TEST(SceneHelpers, VoxelCentreAndToGridFollowDesign) {
    const VolumeGrid g = one_voxel_grid();
    const Vec3 c = g.voxel_centre(6, 2, 5);
    for (int k = 0; k < 3; k++) EXPECT_NEAR(c[k], kBrightCentre[k], 1e-12);
    const Vec3 back = g.to_grid(kBrightCentre);
    EXPECT_NEAR(back[0], 6.0, 1e-12);
    EXPECT_NEAR(back[1], 2.0, 1e-12);
    EXPECT_NEAR(back[2], 5.0, 1e-12);
    const Vec3 corner = g.to_grid({1.5 - 4.5, -2.0 - 3.6, 0.8 - 5.4});  // lower box corner
    for (int k = 0; k < 3; k++) EXPECT_NEAR(corner[k], -0.5, 1e-12);
}

TEST(SceneHelpers, PixelCentreFollowsDesign) {
    const Scene s = one_voxel_scene(BeamKind::cone);
    const GeometryRow &g = s.views[1];
    const Vec3 p = s.pixel_centre(1, 7.0, 30.0);
    const double a = 30.0 - 20.0, b = 7.0 - 15.0;
    for (int k = 0; k < 3; k++) EXPECT_NEAR(p[k], g[3 + k] + a * g[6 + k] + b * g[9 + k], 1e-12);
}

TEST(SceneHelpers, BenchmarkScenesFollowDesign) {
    const Scene s = named_scene("S64");
    EXPECT_EQ(s.beam, BeamKind::cone);
    EXPECT_EQ(s.volume.shape, (std::array<int64_t, 3>{64, 64, 64}));
    for (int k = 0; k < 3; k++) {
        EXPECT_DOUBLE_EQ(s.volume.spacing[k], 1.0);
        EXPECT_DOUBLE_EQ(s.volume.offset[k], 0.0);
    }
    EXPECT_EQ(s.detector.rows, 64);
    EXPECT_EQ(s.detector.cols, 64);
    ASSERT_EQ(s.n_angles(), 360);
    const double sod = 32.0 / std::sin(5.0 * kPi / 180.0), sdd = 2.0 * sod;
    const double du = 2.0 * sdd * std::tan(5.0 * kPi / 180.0) / 64.0;
    EXPECT_NEAR(du, 2.0076, 1e-4);  // the conventions' figure
    for (size_t k : {size_t(0), size_t(1), size_t(97), size_t(359)}) {
        const GeometryRow want = design_cone_row(double(k) * kPi / 180.0, sod, sdd, du, du);
        for (int j = 0; j < 12; j++) EXPECT_NEAR(s.views[k][j], want[j], 1e-9) << "view " << k << " entry " << j;
    }
    const Scene p = named_scene("P64");
    EXPECT_EQ(p.beam, BeamKind::parallel);
    EXPECT_EQ(p.volume.shape, (std::array<int64_t, 3>{64, 64, 64}));
    EXPECT_EQ(p.detector.rows, 64);
    EXPECT_EQ(p.detector.cols, 64);
    ASSERT_EQ(p.n_angles(), 360);
    EXPECT_NEAR(std::hypot(p.views[0][6], p.views[0][7], p.views[0][8]), 1.0, 1e-12);  // 1 mm pixels
    EXPECT_TRUE(is_scene_name("S128"));
    EXPECT_TRUE(is_scene_name("P64"));
    EXPECT_FALSE(is_scene_name("banana"));
}

TEST(SceneHelpers, BeamKindNamesRoundTrip) {
    EXPECT_STREQ(to_string(BeamKind::cone), "cone_vec");
    EXPECT_STREQ(to_string(BeamKind::parallel), "parallel3d_vec");
    EXPECT_EQ(parse_beam_kind("cone_vec"), BeamKind::cone);
    EXPECT_EQ(parse_beam_kind("parallel3d_vec"), BeamKind::parallel);
}

}  // namespace
