// The conventions of DESIGN.md, pinned down by values derived here from its
// formulas alone: a single bright voxel must appear where the geometry puts
// it (signs, axis order, row/column order, the offset), and the scene helpers
// must produce exactly DESIGN.md's rows, pixel centres and grid coordinates.
#include <array>
#include <cmath>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "algorithm1.h"
#include "gjp/forward.h"
#include "test_util.h"

namespace {

using namespace gjp;
using Vec = std::array<double, 3>;
const double kPi = std::acos(-1.0);

double dot(Vec a, Vec b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }
Vec sub(Vec a, Vec b) { return {a[0] - b[0], a[1] - b[1], a[2] - b[2]}; }
Vec cross(Vec a, Vec b) {
    return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

// DESIGN.md: circular cone, angle t.
GeometryRow design_cone_row(double t, double sod, double sdd, double du, double dv) {
    const double odd = sdd - sod;
    return {std::sin(t) * sod,  -std::cos(t) * sod, 0, -std::sin(t) * odd, std::cos(t) * odd, 0,
            std::cos(t) * du,   std::sin(t) * du,   0, 0,                  0,                 dv};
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
const Vec kBrightCentre{3.5, -3.6, 2.0};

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
        s.views.push_back(beam == BeamKind::cone ? design_cone_row(t, 50.0, 100.0, 1.0, 0.9)
                                                 : design_parallel_row(t, 0.5, 0.45));
    }
    return s;
}

// Where the point c lands on the detector of view g: (row, col), continuous.
std::array<double, 2> predicted_pixel(const Scene &s, const GeometryRow &g, Vec c) {
    const Vec first{g[0], g[1], g[2]}, d{g[3], g[4], g[5]}, u{g[6], g[7], g[8]},
        v{g[9], g[10], g[11]};
    const Vec n = cross(u, v);
    Vec x{};
    if (s.beam == BeamKind::cone) {  // the line source -> c meets the plane
        const double t = dot(sub(d, first), n) / dot(sub(c, first), n);
        for (int k = 0; k < 3; k++) x[k] = first[k] + t * (c[k] - first[k]);
    } else {  // c moved along the beam direction onto the plane
        const double t = dot(sub(d, c), n) / dot(first, n);
        for (int k = 0; k < 3; k++) x[k] = c[k] + t * first[k];
    }
    // x - d = a u + b v (u, v need not be orthogonal): 2x2 normal equations.
    const Vec w = sub(x, d);
    const double uu = dot(u, u), uv = dot(u, v), vv = dot(v, v), wu = dot(w, u), wv = dot(w, v);
    const double det = uu * vv - uv * uv;
    const double a = (wu * vv - wv * uv) / det, b = (wv * uu - wu * uv) / det;
    return {b + (double(s.detector.rows) - 1.0) / 2.0, a + (double(s.detector.cols) - 1.0) / 2.0};
}

void check_bright_voxel(const Projections &p, const Scene &s, const std::string &who) {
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
        EXPECT_LE(std::abs(double(best_r) - want[0]), 1.0) << "row: got " << best_r << ", predicted " << want[0];
        EXPECT_LE(std::abs(double(best_c) - want[1]), 1.0) << "col: got " << best_c << ", predicted " << want[1];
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
        check_bright_voxel(reference_forward(one_voxel_volume(), s, "gjp-lin"), s,
                           std::string("reference ") + to_string(beam));
    }
}

class VariantConventions : public ::testing::TestWithParam<Variant> {};

TEST_P(VariantConventions, SeesTheVoxelWhereTheGeometryPutsIt) {
    const Variant &v = GetParam();
    if (v.backend == "opencl" && !opencl_available()) GTEST_SKIP() << "no OpenCL device";
    const Scene s = one_voxel_scene(v.beam);
    check_bright_voxel(forward(one_voxel_volume(), s, v), s, v.name);
}

INSTANTIATE_TEST_SUITE_P(Builtin, VariantConventions, ::testing::ValuesIn(builtin_variants()),
                         [](const ::testing::TestParamInfo<Variant> &info) {
                             return test::param_name(info.param.name);
                         });

// ---- the scene helpers against DESIGN.md's formulas ---------------------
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
    const Vec c = g.voxel_centre(6, 2, 5);
    for (int k = 0; k < 3; k++) EXPECT_NEAR(c[k], kBrightCentre[k], 1e-12);
    const Vec back = g.to_grid(kBrightCentre);
    EXPECT_NEAR(back[0], 6.0, 1e-12);
    EXPECT_NEAR(back[1], 2.0, 1e-12);
    EXPECT_NEAR(back[2], 5.0, 1e-12);
    const Vec corner = g.to_grid({1.5 - 4.5, -2.0 - 3.6, 0.8 - 5.4});  // lower box corner
    for (int k = 0; k < 3; k++) EXPECT_NEAR(corner[k], -0.5, 1e-12);
}

TEST(SceneHelpers, PixelCentreFollowsDesign) {
    const Scene s = one_voxel_scene(BeamKind::cone);
    const GeometryRow &g = s.views[1];
    const Vec p = s.pixel_centre(1, 7.0, 30.0);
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
    EXPECT_NEAR(du, 2.0076, 1e-4);  // DESIGN.md's figure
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

// The pipelines' geometry in grid units, against the conversion of DESIGN.md
// done here: points (P - offset)/s + (N-1)/2, directions d/s.
TEST(SceneHelpers, PipelineGeometryIsInGridUnits) {
    for (BeamKind beam : {BeamKind::cone, BeamKind::parallel}) {
        SCOPED_TRACE(to_string(beam));
        const Scene s = one_voxel_scene(beam);
        const std::vector<float> pg = pipeline_geometry(s);
        ASSERT_EQ(pg.size(), size_t(12 * s.n_angles()));
        for (int64_t k = 0; k < s.n_angles(); k++) {
            const GeometryRow &g = s.views[size_t(k)];
            const Vec first{g[0], g[1], g[2]};
            const Vec p00 = reference::pixel_centre_mm(s, k, 0, 0);
            const Vec first_grid = beam == BeamKind::cone ? reference::point_to_grid(s.volume, first)
                                                          : reference::direction_to_grid(s.volume, first);
            const Vec p00_grid = reference::point_to_grid(s.volume, p00);
            const Vec u_grid = reference::direction_to_grid(s.volume, {g[6], g[7], g[8]});
            const Vec v_grid = reference::direction_to_grid(s.volume, {g[9], g[10], g[11]});
            for (int j = 0; j < 3; j++) {
                const float *row = &pg[size_t(12 * k)];
                if (beam == BeamKind::cone) {
                    EXPECT_NEAR(row[j], first_grid[j], 1e-4) << "source, view " << k;
                } else {  // direction: compare normalised
                    const double len = std::hypot(double(row[0]), double(row[1]), double(row[2]));
                    const double want_len = std::hypot(first_grid[0], first_grid[1], first_grid[2]);
                    EXPECT_NEAR(row[j] / len, first_grid[j] / want_len, 1e-6) << "direction, view " << k;
                }
                EXPECT_NEAR(row[3 + j], p00_grid[j], 1e-4) << "pixel (0, 0), view " << k;
                EXPECT_NEAR(row[6 + j], u_grid[j], 1e-6) << "u, view " << k;
                EXPECT_NEAR(row[9 + j], v_grid[j], 1e-6) << "v, view " << k;
            }
        }
    }
}

}  // namespace
