// Constant volumes: the GJP line integral of a ray that crosses the whole
// volume is a chord length, computed here from the geometry in double.
//
// Why: with the zero exterior, a ray whose driving axis is m meets the N_m
// sampling planes i = 0 .. N_m-1; where its in-plane grid coordinates stay
// within [0, N_k - 1] (between the outer voxel centres) all four Eq. 15
// neighbours lie inside, and their weights w(d) and 1 - w(d) sum to 1 for
// both kernels, so each plane contributes the volume's value. The integral is
// then N_m |rt (.) s| = the length of the ray between the planes p_m = -1/2
// and p_m = N_m - 1/2, i.e. its chord through the box of the voxels (faces
// half a voxel beyond the outer centres), entering and leaving through the
// two driving-axis faces. The chord is computed by ray-box slab intersection
// in mm, with no grid units involved.
//
// Edge rays (docs/conventions.md, zero exterior): an axis-aligned ray at in-plane grid
// coordinate -1 < c < 0 below the first layer sees that layer with weight
// 1 - w(c - floor c); on the face (c = -1/2) half of it, one voxel out none.
#include <array>
#include <cmath>
#include <optional>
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
using test::chord_mm;
using test::grid_point;

// 12 x 10 x 8 voxels of 0.8 x 1.0 x 1.25 mm, off centre.
VolumeGrid chord_grid() {
    VolumeGrid g;
    g.shape = {12, 10, 8};
    g.spacing = {0.8, 1.0, 1.25};
    g.offset = {0.5, -0.3, 0.2};
    return g;
}

// A one-view scene on a 5 x 5 detector of 0.05 mm pixels whose central pixel
// (2, 2) carries the ray through q along r. Cone: source 400 mm before q,
// detector 300 mm after it. Parallel: ray direction r, detector centre q.
Scene single_ray_scene(BeamKind beam, const VolumeGrid &grid, Vec3 q, Vec3 r, double before = 400.0,
                       double after = 300.0) {
    const Vec3 n = unit(r);
    const auto [e1, e2] = normal_basis(n);
    const Vec3 u = scale(e1, 0.05), v = scale(e2, 0.05);
    Scene s;
    s.name = "single-ray";
    s.beam = beam;
    s.volume = grid;
    s.detector.rows = 5;
    s.detector.cols = 5;
    const Vec3 first = beam == BeamKind::cone ? add(q, scale(n, -before)) : r;
    const Vec3 d = beam == BeamKind::cone ? add(q, scale(n, after)) : q;
    s.views.push_back({first[0], first[1], first[2], d[0], d[1], d[2], u[0], u[1], u[2], v[0], v[1], v[2]});
    return s;
}

struct Ray {
    std::string what;
    Vec3 grid_q;  // a point of the ray, in grid coordinates
    Vec3 r;       // direction, mm
};

// Rays that fully cross the volume through the driving-axis faces.
std::vector<Ray> crossing_rays() {
    return {
        {"along +x", {5.5, 4.37, 3.79}, {1, 0, 0}},
        {"along -x", {5.5, 3.21, 4.4}, {-1, 0, 0}},
        {"along +y", {6.3, 4.5, 2.65}, {0, 1, 0}},
        {"along +z", {4.15, 6.6, 3.5}, {0, 0, 1}},
        {"along -z", {7.0, 2.0, 3.5}, {0, 0, -2.5}},  // in-plane on voxel centres
        {"oblique x-driven (1, 0.3, 0.2)", {5.5, 4.5, 3.5}, {1, 0.3, 0.2}},
        {"oblique y-driven (0.25, -1, 0.3)", {5.3, 4.5, 3.6}, {0.25, -1, 0.3}},
        {"oblique z-driven (-0.2, 0.35, 1)", {5.6, 4.4, 3.5}, {-0.2, 0.35, 1}},
        {"oblique x-driven (-1, -0.45, 0.35)", {5.5, 4.6, 3.4}, {-1, -0.45, 0.35}},
    };
}

// nullptr: the reference; otherwise the variant's central pixel. A variant
// whose form does not apply to the scene must refuse it (checked here); the
// case is then left to the generic variants.
std::optional<double> central_pixel(const Variant *variant, const Scene &scene, const Volume &volume, Model model) {
    if (variant && !test::can_run(*variant, scene)) {
        EXPECT_THROW(forward(volume, scene, *variant), gjp::Error) << variant->name;
        return std::nullopt;
    }
    const Projections p =
        variant ? forward(volume, scene, *variant) : reference::reference_forward(volume, scene, model);
    return double(p.at(0, 2, 2));
}

void check_crossing_rays(const Variant *variant, BeamKind beam, Model model, float value) {
    const VolumeGrid grid = chord_grid();
    const Volume volume(grid.shape, value);
    for (const Ray &ray : crossing_rays()) {
        SCOPED_TRACE(ray.what);
        const Vec3 q = grid_point(grid, ray.grid_q);
        ASSERT_TRUE(test::crosses_driving_faces_mm(grid, q, ray.r)) << "test geometry: " << ray.what;
        const double expected = double(value) * chord_mm(grid, q, ray.r);
        ASSERT_GT(expected, 0.0);
        const std::optional<double> pixel =
            central_pixel(variant, single_ray_scene(beam, grid, q, ray.r), volume, model);
        if (!pixel) continue;
        const double got = *pixel;
        EXPECT_NEAR(got, expected, 1e-5 * expected)
            << (variant ? variant->name : std::string("reference")) << ", " << to_string(beam) << ", " << model;
    }
}

// Axis-aligned rays along x just outside / on the lower and upper y faces.
void check_edge_rays(const Variant *variant, BeamKind beam, Model model) {
    const VolumeGrid grid = chord_grid();
    const Volume volume(grid.shape, 1.0f);
    const reference::Kernel kernel = reference::parse_kernel(model);
    const double full = double(grid.shape[0]) * grid.spacing[0];
    const double ny = double(grid.shape[1]);
    // c: in-plane y grid coordinate of the ray; share: weight of the edge layer.
    struct Edge {
        double c, share;
    };
    const std::vector<Edge> edges{
        {-0.5, 0.5},                                            // on the lower face
        {-1.0, 0.0},                                            // one voxel out
        {-1.3, 0.0},                                            // further out
        {-0.75, 1.0 - reference::kernel_weight(kernel, 0.25)},  // inside the border
        {-0.2, 1.0 - reference::kernel_weight(kernel, 0.8)},
        {ny - 0.5, 0.5},                                          // on the upper face
        {ny - 1.0 + 0.3, reference::kernel_weight(kernel, 0.3)},  // inside the border
        {ny, 0.0},                                                // one voxel out
    };
    for (const Edge &e : edges) {
        SCOPED_TRACE("y grid coordinate " + std::to_string(e.c));
        const Vec3 q = grid_point(grid, {5.5, e.c, 3.3});
        const double expected = e.share * full;
        const std::optional<double> pixel =
            central_pixel(variant, single_ray_scene(beam, grid, q, {1, 0, 0}), volume, model);
        if (!pixel) continue;
        const double got = *pixel;
        EXPECT_NEAR(got, expected, 1e-5 * full)
            << (variant ? variant->name : std::string("reference")) << ", " << to_string(beam) << ", " << model;
    }
}

// A ray that misses the box by far.
void check_miss(const Variant *variant, BeamKind beam, Model model) {
    const VolumeGrid grid = chord_grid();
    const Volume volume(grid.shape, 1.0f);
    const Vec3 q = grid_point(grid, {5.5, 20.0, 3.5});
    const std::optional<double> pixel =
        central_pixel(variant, single_ray_scene(beam, grid, q, {1, 0.1, 0.05}), volume, model);
    if (pixel) {
        EXPECT_EQ(*pixel, 0.0);
    }
}

// Cone beam: only the segment from the source to the pixel is integrated.
// Source and/or pixel inside the volume; their driving-axis grid coordinates
// are kept off the sampling planes, so the planes inside the segment are
// unambiguous: the value is their count times the step length |rt (.) s|.
void check_cone_segment(const Variant *variant, Model model) {
    const VolumeGrid grid = chord_grid();  // 12 x 10 x 8 of 0.8 x 1.0 x 1.25 mm
    const Volume volume(grid.shape, 1.0f);
    struct Segment {
        std::string what;
        Vec3 src_grid, pix_grid;  // grid coordinates of source and pixel centre
        int planes;               // sampling planes between them
    };
    const std::vector<Segment> segments{
        {"source inside, +x", {3.4, 4.37, 3.79}, {30.0, 4.37, 3.79}, 8},      // 4..11
        {"pixel inside, +x", {-30.0, 4.37, 3.79}, {8.6, 4.37, 3.79}, 9},      // 0..8
        {"both inside, +x", {3.4, 4.37, 3.79}, {8.6, 4.37, 3.79}, 5},         // 4..8
        {"both inside, -y", {5.1, 7.7, 3.3}, {6.0, 1.2, 4.1}, 6},             // 7..2
        {"source inside, oblique +z", {5.0, 4.0, 1.5}, {7.4, 5.1, 25.0}, 6},  // 2..7
    };
    for (const Segment &sg : segments) {
        SCOPED_TRACE(sg.what);
        const Vec3 src = grid_point(grid, sg.src_grid), pix = grid_point(grid, sg.pix_grid);
        const Vec3 r{pix[0] - src[0], pix[1] - src[1], pix[2] - src[2]};
        // step length in mm: the ray between two planes of its driving axis
        Vec3 rg{r[0] / grid.spacing[0], r[1] / grid.spacing[1], r[2] / grid.spacing[2]};
        const int m = driving_axis(rg);
        const double step = norm(r) / std::abs(rg[m]);
        // the in-plane coordinates stay inside (all samples weigh 1)
        const double expected = sg.planes * step;
        const std::optional<double> pixel =
            central_pixel(variant, single_ray_scene(BeamKind::cone, grid, src, r, 0.0, norm(r)), volume, model);
        if (!pixel) continue;
        const double got = *pixel;
        EXPECT_NEAR(got, expected, 1e-5 * expected)
            << (variant ? variant->name : std::string("reference")) << ", " << model;
    }
}

// ---- the reference itself ------------------------------------------------
class ReferenceChord : public ::testing::TestWithParam<std::tuple<BeamKind, Model>> {};

TEST_P(ReferenceChord, CrossingRaysGiveChordLength) {
    check_crossing_rays(nullptr, std::get<0>(GetParam()), std::get<1>(GetParam()), 1.0f);
}
TEST_P(ReferenceChord, ScalesWithValue) {
    check_crossing_rays(nullptr, std::get<0>(GetParam()), std::get<1>(GetParam()), 2.5f);
}
TEST_P(ReferenceChord, EdgeRaysSeeTheZeroExterior) {
    check_edge_rays(nullptr, std::get<0>(GetParam()), std::get<1>(GetParam()));
}
TEST_P(ReferenceChord, MissingRayIsZero) {
    check_miss(nullptr, std::get<0>(GetParam()), std::get<1>(GetParam()));
}
TEST(ReferenceChordCone, SegmentBetweenSourceAndPixel) {
    check_cone_segment(nullptr, Model::gjp_lin);
    check_cone_segment(nullptr, Model::gjp_spl);
}
INSTANTIATE_TEST_SUITE_P(Reference, ReferenceChord,
                         ::testing::Combine(::testing::Values(BeamKind::cone, BeamKind::parallel),
                                            ::testing::Values(Model::gjp_lin, Model::gjp_spl)),
                         [](const ::testing::TestParamInfo<std::tuple<BeamKind, Model>> &info) {
                             return test::beam_name(std::get<0>(info.param)) + "_" +
                                    test::param_name(std::get<1>(info.param));
                         });

// ---- every built-in variant ---------------------------------------------
class VariantChord : public ::testing::TestWithParam<Variant> {
protected:
    void SetUp() override {
        const Variant &v = GetParam();
        if (v.backend == Backend::opencl && !opencl_available()) GTEST_SKIP() << "no OpenCL device";
        if (!test::reference_knows(v.model))
            GTEST_SKIP() << "chord values are derived for gjp-lin and gjp-spl, not " << v.model;
    }
};

TEST_P(VariantChord, CrossingRaysGiveChordLength) {
    check_crossing_rays(&GetParam(), GetParam().beam, GetParam().model, 1.0f);
}
TEST_P(VariantChord, ScalesWithValue) {
    check_crossing_rays(&GetParam(), GetParam().beam, GetParam().model, 2.5f);
}
TEST_P(VariantChord, EdgeRaysSeeTheZeroExterior) {
    check_edge_rays(&GetParam(), GetParam().beam, GetParam().model);
}
TEST_P(VariantChord, MissingRayIsZero) {
    check_miss(&GetParam(), GetParam().beam, GetParam().model);
}
INSTANTIATE_TEST_SUITE_P(Builtin, VariantChord, ::testing::ValuesIn(builtin_variants()),
                         [](const ::testing::TestParamInfo<Variant> &info) {
                             return test::param_name(info.param.name);
                         });

class ConeVariantChord : public VariantChord {};
TEST_P(ConeVariantChord, SegmentBetweenSourceAndPixel) {
    check_cone_segment(&GetParam(), GetParam().model);
}
INSTANTIATE_TEST_SUITE_P(Builtin, ConeVariantChord, ::testing::ValuesIn(test::variants_of(BeamKind::cone)),
                         [](const ::testing::TestParamInfo<Variant> &info) {
                             return test::param_name(info.param.name);
                         });

}  // namespace
