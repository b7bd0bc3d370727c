// Numerical stability on stiff and extreme cases.
//
// Every case runs every built-in variant that fits its beam (CPU always,
// OpenCL where a device exists) and compares with a value derived here
// independently of the pipelines: analytic chord lengths and layer shares,
// the double-precision reference of Algorithm 1 (tests/reference), or a limit.
//
// Geometry is built so that the intended special positions are exact in the
// pipelines' float32 input: the "dyadic" grid has spacings and offsets that
// are powers of two, so grid coordinates like 3, 3.5 or -1 reach the
// pipeline exactly (floor == ceil really happens, the tie |r_x| = |r_y| is a
// tie). Each ray of the axis/tie/grazing cases is one view with a 1 x 1
// detector, whose pixel is the detector centre, so the ray family holds the
// ray itself (no pixel-step rounding).
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <iomanip>
#include <iostream>
#include <limits>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "algorithm1.h"
#include "gjp/forward.h"
#include "gjp/scene_analysis.h"
#include "stiff_cases.h"
#include "test_util.h"

namespace {

using namespace gjp;
using namespace test::vec3;
using reference::Kernel;
using test::chord_mm;
using test::crosses_driving_faces;
using test::grid_point;
using namespace test::stiff;

// ---- variants and comparisons -------------------------------------------

bool have_opencl() {
    static const bool yes = opencl_available();
    return yes;
}

// Every built-in variant that fits the scene (its beam, and for specialised
// forms the scene's rays) and that the reference can check: CPU always,
// OpenCL where a device exists.
std::vector<Variant> variants_for(const Scene &scene) {
    const SceneTraits traits = analyse_scene(scene);
    std::vector<Variant> out;
    for (const Variant &v : builtin_variants()) {
        if (v.beam != scene.beam || !test::reference_knows(v.model)) continue;
        if (!variant_can_run(v, traits)) continue;
        if (v.backend == Backend::opencl && !have_opencl()) continue;
        if (v.backend != Backend::cpu && v.backend != Backend::opencl) continue;
        out.push_back(v);
    }
    if (out.empty()) ADD_FAILURE() << "no variant fits the scene";
    return out;
}

// The reference, per pixel, in double (not rounded to float).
std::vector<double> reference_values(const Volume &volume, const Scene &scene, Kernel kernel) {
    std::vector<double> out;
    for (int64_t a = 0; a < scene.n_angles(); a++)
        for (int64_t r = 0; r < scene.detector.rows; r++)
            for (int64_t c = 0; c < scene.detector.cols; c++)
                out.push_back(reference::reference_pixel(volume, scene, a, r, c, kernel));
    return out;
}

// Per pixel: |got - want| <= tol * max(|want|, floor); want == 0 exactly
// demands got == 0 exactly (the zero exterior, misses).
void expect_per_pixel(const Projections &got, const std::vector<double> &want, double tol, double floor,
                      const std::string &what, const std::vector<std::string> *labels = nullptr) {
    ASSERT_EQ(got.data.size(), want.size());
    int reported = 0;
    for (size_t k = 0; k < want.size(); k++) {
        const double g = double(got.data[k]);
        const std::string label = labels ? (*labels)[k] : "pixel " + std::to_string(k);
        bool ok;
        if (want[k] == 0.0) ok = g == 0.0;
        else ok = std::isfinite(g) && std::abs(g - want[k]) <= tol * std::max(std::abs(want[k]), floor);
        if (!ok && reported++ < 12)
            ADD_FAILURE() << what << ", " << label << ": got " << std::setprecision(10) << g << ", expected " << want[k]
                          << " (tolerance " << tol << " relative)";
    }
    EXPECT_EQ(reported, 0) << what << ": " << reported << " of " << want.size() << " rays off";
}

// ---- analytic values -------------------------------------------------------

double voxel_or_zero(const Volume &v, int64_t x, int64_t y, int64_t z) {
    if (x < 0 || y < 0 || z < 0 || x >= v.shape[0] || y >= v.shape[1] || z >= v.shape[2]) return 0.0;
    return double(v.at(x, y, z));
}

// A ray along axis m (either sense) at in-plane grid coordinates c1 (axis
// m+1) and c2 (axis m+2) crosses every plane i = 0 .. N_m - 1 at the same
// in-plane point: its integral is s_m times the sum of the separable
// (tensor-product) interpolation of each plane, against the zero exterior.
double axis_ray_value(const Volume &v, const VolumeGrid &grid, int m, double c1, double c2, Kernel kernel) {
    const int k1 = (m + 1) % 3, k2 = (m + 2) % 3;
    const double f1 = std::floor(c1), f2 = std::floor(c2);
    const int64_t j1[2] = {int64_t(f1), int64_t(std::ceil(c1))};
    const int64_t j2[2] = {int64_t(f2), int64_t(std::ceil(c2))};
    const double w1 = reference::kernel_weight(kernel, c1 - f1);
    const double w2 = reference::kernel_weight(kernel, c2 - f2);
    const double W1[2] = {w1, 1.0 - w1}, W2[2] = {w2, 1.0 - w2};
    double sum = 0.0;
    for (int64_t i = 0; i < v.shape[m]; i++)
        for (int a = 0; a < 2; a++)
            for (int b = 0; b < 2; b++) {
                if (W1[a] * W2[b] == 0.0) continue;
                int64_t idx[3];
                idx[m] = i;
                idx[k1] = j1[a];
                idx[k2] = j2[b];
                sum += W1[a] * W2[b] * voxel_or_zero(v, idx[0], idx[1], idx[2]);
            }
    return sum * grid.spacing[m];
}

// ---- 1. rays along the axes ------------------------------------------------

void check_axis_rays(const VolumeGrid &grid, BeamKind beam, bool random) {
    const Volume volume = random ? test::random_volume(grid.shape, 7u) : Volume(grid.shape, 1.0f);
    const std::vector<AxisRay> rays = axis_rays(grid);
    const std::vector<GridRay> grid_rays = axis_grid_rays(grid, rays);
    std::vector<std::string> labels;
    for (const AxisRay &a : rays) labels.push_back(a.what);
    const Scene scene = ray_scene(beam, grid, grid_rays);
    for (const Variant &v : variants_for(scene)) {
        SCOPED_TRACE(v.name);
        const Kernel kernel = reference::parse_kernel(v.model);
        std::vector<double> want;
        for (const AxisRay &a : rays) want.push_back(axis_ray_value(volume, grid, a.m, a.c1, a.c2, kernel));
        // cross-check the analytic values against the reference itself
        const std::vector<double> ref = reference_values(volume, scene, kernel);
        for (size_t k = 0; k < want.size(); k++)
            ASSERT_NEAR(ref[k], want[k], 1e-9 * (1.0 + std::abs(want[k]))) << labels[k];
        const Projections got = forward(volume, scene, v);
        expect_per_pixel(got, want, 1e-5, 1.0, v.name, &labels);
    }
}

class StiffAxis : public ::testing::TestWithParam<BeamKind> {};
TEST_P(StiffAxis, ConstantVolumeDyadicGrid) {
    check_axis_rays(dyadic_grid(), GetParam(), false);
}
TEST_P(StiffAxis, RandomVolumeDyadicGrid) {
    check_axis_rays(dyadic_grid(), GetParam(), true);
}
TEST_P(StiffAxis, RandomVolumeInexactGrid) {
    check_axis_rays(inexact_grid(), GetParam(), true);
}

// ---- 2. ties of the driving axis -------------------------------------------

void check_ties(const VolumeGrid &grid, BeamKind beam, bool random) {
    const Volume volume = random ? test::random_volume(grid.shape, 11u) : Volume(grid.shape, 1.0f);
    const Vec3 centre{0.5 * double(grid.shape[0] - 1), 0.5 * double(grid.shape[1] - 1),
                      0.5 * double(grid.shape[2] - 1)};
    std::vector<GridRay> rays;
    std::vector<std::string> labels;
    for (const Vec3 &d : tie_directions())
        for (const Vec3 &off : tie_offsets()) {
            rays.push_back({add(centre, off), d});
            std::ostringstream os;
            os << "direction (" << d[0] << "," << d[1] << "," << d[2] << ") through centre+(" << off[0] << "," << off[1]
               << "," << off[2] << ")";
            labels.push_back(os.str());
        }
    const Scene scene = ray_scene(beam, grid, rays);
    for (const Variant &v : variants_for(scene)) {
        SCOPED_TRACE(v.name);
        const Kernel kernel = reference::parse_kernel(v.model);
        const std::vector<double> want = reference_values(volume, scene, kernel);
        if (!random) {
            // constant volume: the reference's value is the analytic chord
            for (size_t k = 0; k < rays.size(); k++)
                if (crosses_driving_faces(grid, rays[k].q, rays[k].d)) {
                    ASSERT_NEAR(want[k], chord_mm(grid, grid_point(grid, rays[k].q), grid_dir_to_mm(grid, rays[k].d)),
                                1e-9)
                        << labels[k];
                }
        }
        const Projections got = forward(volume, scene, v);
        expect_per_pixel(got, want, 1e-5, 1.0, v.name, &labels);
    }
}

// Continuity through a tie: the direction turned by -1e-6, 0, +1e-6 rad.
// Rotations about the plane normal keep a 2D tie's ray in its plane and swap
// the driving axis. The space diagonal is turned about generic axes only, so
// that no two components stay tied on either side (a persisting tie such as
// x < y = z would leave the choice between y and z to rounding).
//
// What the algorithm itself does there (checked on the reference):
// - a planar tie (|r_x| = |r_y|, r_z = 0) is continuous for any volume: the
//   x-driven samples (i, i + c) and the y-driven samples (j - c, j) weigh the
//   same voxels with the same weights, as w(1 - d) = 1 - w(d) for both kernels;
// - at a tie of three axes (or of two with the third nonzero) Algorithm 1
//   jumps, by a few percent on a random volume (the x-driven samples
//   interpolate in (y, z), the z-driven ones in (x, y): other voxel pairs);
//   on a constant volume it is continuous where the ray crosses the driving
//   faces (chord length), e.g. through the centre of a cube.
// Where the algorithm is continuous, the pipelines must be to 1e-5; elsewhere
// they must match the reference on each side of the tie.

void check_turn_through_tie(const VolumeGrid &grid, BeamKind beam, bool random) {
    const Volume volume = random ? test::random_volume(grid.shape, 13u) : Volume(grid.shape, 1.0f);
    const double *angles = kTurnAngles;
    const std::vector<TurnCase> cases = turn_cases();
    const std::vector<Vec3> pivots = turn_pivots(grid);
    const std::vector<GridRay> rays = turn_grid_rays(grid);
    const Scene scene = ray_scene(beam, grid, rays);
    for (const Variant &v : variants_for(scene)) {
        SCOPED_TRACE(v.name);
        const Kernel kernel = reference::parse_kernel(v.model);
        const std::vector<double> ref = reference_values(volume, scene, kernel);
        const Projections got = forward(volume, scene, v);
        for (size_t c = 0; c < cases.size(); c++)
            for (size_t p = 0; p < pivots.size(); p++) {
                const size_t k0 = (c * pivots.size() + p) * 3;
                std::ostringstream label;
                label << "tie (" << cases[c].d[0] << "," << cases[c].d[1] << "," << cases[c].d[2] << ") turned about ("
                      << cases[c].axis[0] << "," << cases[c].axis[1] << "," << cases[c].axis[2] << "), pivot " << p;
                const double g[3] = {got.data[k0], got.data[k0 + 1], got.data[k0 + 2]};
                const double r[3] = {ref[k0], ref[k0 + 1], ref[k0 + 2]};
                const double scale_v = std::max({std::abs(r[0]), std::abs(r[1]), std::abs(r[2]), 1e-30});
                const double ref_jump = (std::max({r[0], r[1], r[2]}) - std::min({r[0], r[1], r[2]})) / scale_v;
                const double got_jump = (std::max({g[0], g[1], g[2]}) - std::min({g[0], g[1], g[2]})) / scale_v;
                // each side against the reference
                for (int a = 0; a < 3; a++)
                    EXPECT_NEAR(g[a], r[a], 1e-5 * scale_v) << label.str() << ", angle " << angles[a] << " rad";
                if (cases[c].planar || (!random && p == 0)) {
                    // The algorithm is continuous here (see the report in
                    // the suite's comment): so must the pipelines be.
                    EXPECT_LE(ref_jump, 1e-5) << label.str() << " (reference)";
                    EXPECT_LE(got_jump, 1e-5)
                        << label.str() << ": values " << std::setprecision(10) << g[0] << ", " << g[1] << ", " << g[2];
                } else if (v.backend == Backend::cpu && v.model == Model::gjp_lin) {
                    std::cout << "[   info   ] " << label.str() << (random ? ", random" : ", constant")
                              << " volume: Algorithm 1 "
                              << " itself jumps by " << ref_jump << " relative (pipeline " << got_jump << ")\n";
                }
            }
    }
}

class StiffTie : public ::testing::TestWithParam<BeamKind> {};
TEST_P(StiffTie, ConstantCube) {
    check_ties(cube_grid(), GetParam(), false);
}
TEST_P(StiffTie, RandomCube) {
    check_ties(cube_grid(), GetParam(), true);
}
TEST_P(StiffTie, ConstantAnisotropic) {
    check_ties(aniso_cube_grid(), GetParam(), false);
}
TEST_P(StiffTie, RandomAnisotropic) {
    check_ties(aniso_cube_grid(), GetParam(), true);
}
TEST_P(StiffTie, TurnThroughTieConstant) {
    check_turn_through_tie(cube_grid(), GetParam(), false);
}
TEST_P(StiffTie, TurnThroughTieRandom) {
    check_turn_through_tie(cube_grid(), GetParam(), true);
}
TEST_P(StiffTie, TurnThroughTieRandomAnisotropic) {
    check_turn_through_tie(aniso_cube_grid(), GetParam(), true);
}

// ---- 3. grazing oblique rays: edges and corners ------------------------------

void check_grazing_oblique(BeamKind beam) {
    const VolumeGrid grid = dyadic_grid();
    const std::vector<GrazingRay> rays = grazing_rays();
    std::vector<GridRay> grid_rays;
    std::vector<std::string> labels;
    for (const GrazingRay &g : rays) {
        grid_rays.push_back(g.ray);
        labels.push_back(g.what);
    }
    const Scene scene = ray_scene(beam, grid, grid_rays);
    for (bool random : {false, true}) {
        const Volume volume = random ? test::random_volume(grid.shape, 17u) : Volume(grid.shape, 1.0f);
        for (const Variant &v : variants_for(scene)) {
            SCOPED_TRACE(v.name + (random ? ", random" : ", constant"));
            const std::vector<double> want = reference_values(volume, scene, reference::parse_kernel(v.model));
            for (size_t k = 0; k < rays.size(); k++) {
                if (rays[k].nothing) ASSERT_EQ(want[k], 0.0) << labels[k] << " (reference)";
                else ASSERT_GT(want[k], 0.0) << labels[k] << " (reference)";
            }
            expect_per_pixel(forward(volume, scene, v), want, 1e-5, 1.0, v.name, &labels);
        }
    }
}

class StiffGrazing : public ::testing::TestWithParam<BeamKind> {};
TEST_P(StiffGrazing, EdgesCornersAndMisses) {
    check_grazing_oblique(GetParam());
}

// ---- 4. far source ----------------------------------------------------------

// The naive float32 formulation: a = the source in grid units, r = pixel -
// source, p = a + (i - a_m) rt, everything in float (for the report only).
float naive_pixel(const Volume &vol, const Scene &s, int64_t angle, int64_t row, int64_t col, Kernel kernel) {
    const GeometryRow &g = s.views[size_t(angle)];
    const VolumeGrid &grid = s.volume;
    const float hc = 0.5f * float(s.detector.cols - 1), hr = 0.5f * float(s.detector.rows - 1);
    float a[3], r[3], sp[3];
    for (int k = 0; k < 3; k++) {
        const float off = float(grid.offset[k]), c = 0.5f * float(grid.shape[k] - 1);
        sp[k] = float(grid.spacing[k]);
        const float pix_mm =
            float(g[3 + k]) + (float(col) - hc) * float(g[6 + k]) + (float(row) - hr) * float(g[9 + k]);
        a[k] = (float(g[k]) - off) / sp[k] + c;
        const float pix = (pix_mm - off) / sp[k] + c;
        r[k] = pix - a[k];
    }
    int m = 0;
    for (int k = 1; k < 3; k++)
        if (std::abs(r[k]) > std::abs(r[m])) m = k;
    float rt[3];
    for (int k = 0; k < 3; k++) rt[k] = r[k] / r[m];
    rt[m] = 1.0f;
    float step = 0.0f;
    for (int k = 0; k < 3; k++) step += (rt[k] * sp[k]) * (rt[k] * sp[k]);
    step = std::sqrt(step);
    auto wf = [&](float d) { return kernel == Kernel::lin ? 1.0f - d : 1.0f - 3.0f * d * d + 2.0f * d * d * d; };
    float acc = 0.0f;
    for (int64_t i = 0; i < vol.shape[m]; i++) {
        const float t = (float(i) - a[m]) / r[m];
        if (t < 0.0f || t > 1.0f) continue;
        float p[3];
        for (int k = 0; k < 3; k++) p[k] = a[k] + (float(i) - a[m]) * rt[k];
        p[m] = float(i);
        int64_t fl[3], cl[3];
        float wfl[3], wcl[3];
        for (int k = 0; k < 3; k++) {
            const float f = std::floor(p[k]);
            fl[k] = int64_t(f);
            cl[k] = int64_t(std::ceil(p[k]));
            wfl[k] = wf(p[k] - f);
            wcl[k] = 1.0f - wfl[k];
        }
        wfl[m] = wcl[m] = 1.0f;
        auto V = [&](int64_t x, int64_t y, int64_t z) { return float(voxel_or_zero(vol, x, y, z)); };
        acc += V(fl[0], fl[1], fl[2]) * wfl[0] * wfl[1] * wfl[2] + V(fl[0], cl[1], cl[2]) * wfl[0] * wcl[1] * wcl[2] +
               V(cl[0], fl[1], cl[2]) * wcl[0] * wfl[1] * wcl[2] + V(cl[0], cl[1], fl[2]) * wcl[0] * wcl[1] * wfl[2];
    }
    return acc * step;
}

TEST(StiffFarSource, StableToTheDoubleReferenceAndConvergesToParallel) {
    const VolumeGrid grid = far_grid();
    const Volume volume = test::random_volume(grid.shape, 23u);
    const std::vector<double> distances{1e2, 1e3, 1e4, 1e5, 1e6, 1e7};
    const std::vector<Variant> cone = variants_for(far_scene(BeamKind::cone, distances.front()));
    const std::vector<Variant> par = variants_for(far_scene(BeamKind::parallel, 0.0));

    std::ostringstream table;
    table << std::setw(10) << "distance";
    for (const Variant &v : cone) table << std::setw(28) << ("stable " + v.name);
    table << std::setw(14) << "naive lin" << std::setw(14) << "naive spl" << std::setw(16) << "ref vs parallel"
          << "\n";

    std::vector<double> to_parallel;
    std::vector<double> naive_at_far(2, 0.0), stable_at_far(2, 0.0);
    for (double D : distances) {
        const Scene scene = far_scene(BeamKind::cone, D);
        table << std::setw(10) << std::scientific << std::setprecision(0) << D;
        for (const Variant &v : cone) {
            const Kernel kernel = reference::parse_kernel(v.model);
            const std::vector<double> ref = reference_values(volume, scene, kernel);
            const double err = test::rel_l2(ref, forward(volume, scene, v).data);
            table << std::setw(28) << std::setprecision(2) << err;
            EXPECT_LE(err, 1e-5) << v.name << " at source distance " << D;
            if (v.backend == Backend::cpu && D == distances.back()) stable_at_far[kernel == Kernel::lin ? 0 : 1] = err;
        }
        for (Kernel kernel : {Kernel::lin, Kernel::spl}) {
            const std::vector<double> ref = reference_values(volume, scene, kernel);
            std::vector<float> naive;
            for (int64_t r = 0; r < scene.detector.rows; r++)
                for (int64_t c = 0; c < scene.detector.cols; c++)
                    naive.push_back(naive_pixel(volume, scene, 0, r, c, kernel));
            const double err = test::rel_l2(ref, naive);
            table << std::setw(14) << std::setprecision(2) << err;
            if (D == distances.back()) naive_at_far[kernel == Kernel::lin ? 0 : 1] = err;
        }
        const std::vector<double> ref_cone = reference_values(volume, scene, Kernel::lin);
        const std::vector<double> ref_par = reference_values(volume, far_scene(BeamKind::parallel, 0.0), Kernel::lin);
        to_parallel.push_back(test::rel_l2(ref_par, ref_cone));
        table << std::setw(16) << std::setprecision(2) << to_parallel.back() << "\n";
    }
    std::cout << "[   info   ] far source, relative l2 against the double reference:\n" << table.str();
    RecordProperty("far_source_table", table.str());

    // The naive formulation is worse than the stable one far away.
    for (int k = 0; k < 2; k++) EXPECT_GT(naive_at_far[k], stable_at_far[k]);

    // Converging to the parallel beam roughly as 1 / distance.
    for (size_t k = 1; k < to_parallel.size(); k++) {
        const double ratio = to_parallel[k] / to_parallel[k - 1];
        EXPECT_GT(ratio, 0.02) << "distance " << distances[k];
        EXPECT_LT(ratio, 0.3) << "distance " << distances[k];
    }
    EXPECT_LT(to_parallel.back(), 1e-5);
    // ... and the parallel-beam pipelines meet the far cone's reference.
    const std::vector<double> ref_far = reference_values(volume, far_scene(BeamKind::cone, 1e7), Kernel::lin);
    for (const Variant &v : par) {
        if (v.model != Model::gjp_lin) continue;
        const double err = test::rel_l2(ref_far, forward(volume, far_scene(BeamKind::parallel, 0.0), v).data);
        EXPECT_LE(err, 1e-5) << v.name << " against the cone reference at 1e7";
    }
}

// ---- 5. source and pixel inside the volume ----------------------------------

TEST(StiffSegment, SourceOnTheFaceOrInsideAndPixelInside) {
    const VolumeGrid grid = dyadic_grid();  // 12 x 10 x 8 of 0.5 x 1 x 2 mm
    const Volume ones(grid.shape, 1.0f);
    struct Segment {
        std::string what;
        Vec3 src, pix;  // grid coordinates
        int planes;     // sampling planes in [src_m, pix_m]
    };
    const std::vector<Segment> segments{
        {"source on the lower x face", {-0.5, 4.25, 3.75}, {30.0, 4.25, 3.75}, 12},
        {"source on the upper x face, going -x", {11.5, 4.25, 3.75}, {-30.0, 4.25, 3.75}, 12},
        {"source inside", {3.375, 4.25, 3.75}, {30.0, 4.25, 3.75}, 8},
        {"pixel inside", {-30.0, 4.25, 3.75}, {8.625, 4.25, 3.75}, 9},
        {"both inside", {3.375, 4.25, 3.75}, {8.625, 4.25, 3.75}, 5},
        {"source on the face, pixel inside", {-0.5, 4.25, 3.75}, {5.5, 4.25, 3.75}, 6},
        {"both inside, -y oblique", {5.125, 7.75, 3.25}, {6.0, 1.25, 4.125}, 6},
        {"source on the lower z face, oblique", {5.0, 4.0, -0.5}, {5.5, 5.25, 30.0}, 8},
        {"both inside, oblique z", {5.0, 4.0, 1.5}, {7.375, 5.125, 5.625}, 4},
    };
    Scene scene;
    scene.name = "segments";
    scene.beam = BeamKind::cone;
    scene.volume = grid;
    scene.detector = {1, 1};
    std::vector<double> want;
    std::vector<std::string> labels;
    for (const Segment &sg : segments) {
        const Vec3 src = grid_point(grid, sg.src), pix = grid_point(grid, sg.pix);
        const Vec3 n = unit(sub(pix, src));
        const auto [u, v] = normal_basis(n);
        scene.views.push_back({src[0], src[1], src[2], pix[0], pix[1], pix[2], u[0], u[1], u[2], v[0], v[1], v[2]});
        const Vec3 rg = sub(sg.pix, sg.src);
        const int m = driving_axis(rg);
        want.push_back(double(sg.planes) * norm(sub(pix, src)) / std::abs(rg[m]));
        labels.push_back(sg.what);
    }
    for (const Variant &v : variants_for(scene)) {
        SCOPED_TRACE(v.name);
        const std::vector<double> ref = reference_values(ones, scene, reference::parse_kernel(v.model));
        for (size_t k = 0; k < want.size(); k++) ASSERT_NEAR(ref[k], want[k], 1e-9) << labels[k];
        expect_per_pixel(forward(ones, scene, v), want, 1e-5, 1.0, v.name + ", constant", &labels);
        const Volume random = test::random_volume(grid.shape, 29u);
        const std::vector<double> ref_r = reference_values(random, scene, reference::parse_kernel(v.model));
        expect_per_pixel(forward(random, scene, v), ref_r, 1e-5, 1.0, v.name + ", random", &labels);
    }
}

// A whole detector inside the volume, a source inside or on the face.
TEST(StiffSegment, DetectorInsideTheVolume) {
    const VolumeGrid grid = inexact_grid();
    const Volume volume = test::random_volume(grid.shape, 31u);
    Scene s;
    s.name = "detector-inside";
    s.beam = BeamKind::cone;
    s.volume = grid;
    s.detector = {16, 13};
    // source on the lower x face (world), detector plane tilted through the volume
    const double x_face = grid.offset[0] - 0.5 * double(grid.shape[0]) * grid.spacing[0];
    // (numbers off round values, so that no pixel lies exactly on a sampling
    // plane, where including the end plane is a matter of rounding)
    s.views.push_back(
        {x_face, 0.1037, 0.3121, 2.0131, -0.2173, 0.4093, 0.0513, 0.3037, 0.0217, 0.3071, 0.0113, 0.4519});
    s.views.push_back(
        {-2.5117, 1.0213, -0.5031, 3.0173, -0.5119, 1.5071, -0.1031, 0.3517, 0.0043, 0.2053, 0.0031, 0.5037});
    s.views.push_back(
        {1.0097, -3.0131, 2.0213, -1.0171, 2.5137, -2.0093, 0.3041, 0.1013, 0.0027, 0.0019, 0.2017, 0.6043});
    for (const Variant &v : variants_for(s)) {
        SCOPED_TRACE(v.name);
        const std::vector<double> ref = reference_values(volume, s, reference::parse_kernel(v.model));
        const Projections got = forward(volume, s, v);
        EXPECT_LE(test::rel_l2(ref, got.data), 1e-5) << v.name;
        expect_per_pixel(got, ref, 1e-4, 1.0, v.name);
    }
}

// ---- 6. volume shapes, spacing, offset ---------------------------------------

class StiffShape : public ::testing::TestWithParam<std::tuple<ShapeCase, BeamKind>> {};

TEST_P(StiffShape, MatchesReference) {
    const ShapeCase &c = std::get<0>(GetParam());
    const BeamKind beam = std::get<1>(GetParam());
    const VolumeGrid grid = grid_of(c);
    const Volume volume = test::random_volume(grid.shape, 37u);
    const Scene scene = random_scene(beam, grid, 6, 41u);
    for (const Variant &v : variants_for(scene)) {
        SCOPED_TRACE(v.name);
        const std::vector<double> ref = reference_values(volume, scene, reference::parse_kernel(v.model));
        double norm2 = 0.0;
        for (double x : ref) norm2 += x * x;
        ASSERT_GT(norm2, 0.0) << "test geometry: the scene misses the volume";
        const Projections got = forward(volume, scene, v);
        EXPECT_LE(test::rel_l2(ref, got.data), 1e-5) << v.name;
        if (c.offset[0] != 0.0) {
            // the scene moved along with the volume: the same as at the origin
            Scene at_origin = scene;
            at_origin.volume.offset = {0, 0, 0};
            for (GeometryRow &g : at_origin.views)
                for (int k = 0; k < 3; k++) {
                    if (beam == BeamKind::cone) g[size_t(k)] -= c.offset[size_t(k)];
                    g[size_t(3 + k)] -= c.offset[size_t(k)];
                }
            const std::vector<double> ref0 = reference_values(volume, at_origin, reference::parse_kernel(v.model));
            EXPECT_LE(test::rel_l2(ref0, ref), 1e-9) << "reference, moved scene";
            EXPECT_LE(test::rel_l2(ref0, got.data), 1e-5) << v.name << " against the scene at the origin";
        }
    }
}

TEST(StiffShape, SingleVoxelAnalytic) {
    VolumeGrid grid;
    grid.shape = {1, 1, 1};
    grid.spacing = {0.5, 1.0, 2.0};
    Volume volume(grid.shape, 3.0f);
    // along x, y, z through the centre: s_m * V; along the grid diagonal
    // (a tie, x drives): one plane, the sample at the centre, |rt (.) s| * V.
    const std::vector<GridRay> rays{{{0, 0, 0}, {1, 0, 0}}, {{0, 0, 0}, {0, 1, 0}},   {{0, 0, 0}, {0, 0, -1}},
                                    {{0, 0, 0}, {1, 1, 1}}, {{0, 0.5, 0}, {1, 0, 0}}, {{0, 1, 0}, {1, 0, 0}}};
    const double diag = std::sqrt(0.25 + 1.0 + 4.0);
    const std::vector<double> want{1.5, 3.0, 6.0, 3.0 * diag, 0.75, 0.0};
    for (BeamKind beam : {BeamKind::cone, BeamKind::parallel}) {
        const Scene scene = ray_scene(beam, grid, rays);
        for (const Variant &v : variants_for(scene)) {
            SCOPED_TRACE(v.name);
            expect_per_pixel(forward(volume, scene, v), want, 1e-6, 1.0, v.name);
        }
    }
}

INSTANTIATE_TEST_SUITE_P(Shapes, StiffShape,
                         ::testing::Combine(::testing::ValuesIn(shape_cases()),
                                            ::testing::Values(BeamKind::cone, BeamKind::parallel)),
                         [](const ::testing::TestParamInfo<std::tuple<ShapeCase, BeamKind>> &info) {
                             return std::get<0>(info.param).name +
                                    (std::get<1>(info.param) == BeamKind::cone ? "_cone" : "_parallel");
                         });

// ---- 7. wide cones and random orientations -----------------------------------

TEST(StiffCone, WideCones) {
    VolumeGrid grid;
    grid.shape = {16, 16, 16};
    const Volume volume = test::random_volume(grid.shape, 43u);
    // full cone angle 2 atan(W / SDD) of 60, 90, 120 and 150 degrees
    for (double full_deg : {60.0, 90.0, 120.0, 150.0}) {
        SCOPED_TRACE("cone angle " + std::to_string(full_deg));
        const Scene s = wide_cone_scene(full_deg);
        for (const Variant &v : variants_for(s)) {
            SCOPED_TRACE(v.name);
            const std::vector<double> ref = reference_values(volume, s, reference::parse_kernel(v.model));
            EXPECT_LE(test::rel_l2(ref, forward(volume, s, v).data), 1e-5) << v.name;
        }
    }
}

TEST(StiffCone, RandomOrientations) {
    const VolumeGrid grid = inexact_grid();
    const Volume volume = test::random_volume(grid.shape, 47u);
    for (double sod_factor : {1.2, 3.0, 20.0}) {
        SCOPED_TRACE("source at " + std::to_string(sod_factor) + " half diagonals");
        const Scene s = random_scene(BeamKind::cone, grid, 16, 53u, 17, 19, sod_factor);
        for (const Variant &v : variants_for(s)) {
            SCOPED_TRACE(v.name);
            const std::vector<double> ref = reference_values(volume, s, reference::parse_kernel(v.model));
            EXPECT_LE(test::rel_l2(ref, forward(volume, s, v).data), 1e-5) << v.name;
        }
    }
    const Scene p = random_scene(BeamKind::parallel, grid, 16, 59u, 17, 19);
    for (const Variant &v : variants_for(p)) {
        SCOPED_TRACE(v.name);
        const std::vector<double> ref = reference_values(volume, p, reference::parse_kernel(v.model));
        EXPECT_LE(test::rel_l2(ref, forward(volume, p, v).data), 1e-5) << v.name;
    }
}

// ---- 8. values: huge, denormal, zero, NaN ---------------------------------------

class StiffValues : public ::testing::TestWithParam<BeamKind> {};

TEST_P(StiffValues, HugeValuesDoNotOverflow) {
    const BeamKind beam = GetParam();
    VolumeGrid grid;
    grid.shape = {12, 10, 8};
    // a single voxel of 1e30, of 2e38 (near FLT_MAX), and a volume of 1e30
    Volume single(grid.shape, 0.0f);
    single.at(5, 4, 3) = 1e30f;
    Volume near_max(grid.shape, 0.0f);
    near_max.at(5, 4, 3) = 2e38f;  // times the diagonal step sqrt(2): 2.8e38 < FLT_MAX
    const Volume all(grid.shape, 1e30f);
    const std::vector<GridRay> rays{{{5, 4, 3}, {1, 0, 0}},
                                    {{5, 4.5, 3}, {1, 0, 0}},
                                    {{5, 4, 3}, {0, 0, 1}},
                                    {{5, 4, 3}, {1, 1, 0}},
                                    {{5, 4.3, 3.2}, {0.3, 1, 0.2}}};
    const Scene scene = ray_scene(beam, grid, rays);
    for (const Variant &v : variants_for(scene)) {
        SCOPED_TRACE(v.name);
        const Kernel kernel = reference::parse_kernel(v.model);
        for (const Volume *vol : std::vector<const Volume *>{&single, &near_max, &all}) {
            const std::vector<double> ref = reference_values(*vol, scene, kernel);
            const Projections got = forward(*vol, scene, v);
            for (size_t k = 0; k < ref.size(); k++) {
                ASSERT_LT(ref[k], double(std::numeric_limits<float>::max())) << "test geometry";
                EXPECT_TRUE(std::isfinite(got.data[k])) << "ray " << k << ": " << got.data[k];
                EXPECT_NEAR(got.data[k], ref[k], 1e-5 * std::abs(ref[k])) << "ray " << k;
            }
        }
    }
}

TEST_P(StiffValues, DenormalsAndZeros) {
    const BeamKind beam = GetParam();
    const VolumeGrid grid = dyadic_grid();
    const Scene scene = random_scene(beam, grid, 4, 61u);
    const float tiny = 1e-39f;  // a denormal (FLT_MIN is 1.18e-38)
    ASSERT_LT(tiny, std::numeric_limits<float>::min());
    ASSERT_GT(tiny, 0.0f);
    Volume denormal = test::random_volume(grid.shape, 67u);
    for (float &x : denormal.data) x = tiny * (0.5f + x);
    const Volume zeros(grid.shape, 0.0f);
    for (const Variant &v : variants_for(scene)) {
        SCOPED_TRACE(v.name);
        const Kernel kernel = reference::parse_kernel(v.model);
        const std::vector<double> ref = reference_values(denormal, scene, kernel);
        const Projections got = forward(denormal, scene, v);
        // denormals carry 1.4e-45 absolute precision: allow some ulps per sample
        const double slack = 200.0 * double(std::numeric_limits<float>::denorm_min());
        int flushed = 0, off = 0;
        for (size_t k = 0; k < ref.size(); k++) {
            if (ref[k] > 0.0 && got.data[k] == 0.0f) flushed++;
            if (!(std::abs(double(got.data[k]) - ref[k]) <= 1e-5 * ref[k] + slack)) off++;
        }
        EXPECT_EQ(flushed, 0) << "denormal values flushed to zero in " << flushed << " rays";
        EXPECT_EQ(off, 0) << off << " of " << ref.size() << " rays off the reference";
        EXPECT_LE(test::rel_l2(ref, got.data), 1e-4);
        const Projections z = forward(zeros, scene, v);
        for (float x : z.data) ASSERT_EQ(x, 0.0f);
    }
}

// Distance (grid units) from point c to the ray q + t d.
double distance_to_line(Vec3 c, Vec3 q, Vec3 d) {
    const Vec3 w = sub(c, q);
    return norm(cross(w, d)) / norm(d);
}

TEST_P(StiffValues, NaNVoxelReachesOnlyItsRays) {
    const BeamKind beam = GetParam();
    const VolumeGrid grid = dyadic_grid();
    const Vec3 bad{5, 4, 3};
    Volume with_nan = test::random_volume(grid.shape, 71u);
    Volume with_zero = with_nan;
    with_nan.at(5, 4, 3) = std::numeric_limits<float>::quiet_NaN();
    with_zero.at(5, 4, 3) = 0.0f;
    // Rays along x, y, z on a lattice of in-plane points, and oblique rays.
    std::vector<GridRay> rays;
    for (int m = 0; m < 3; m++)
        for (double a = -1.25; a <= 10.0; a += 0.75)
            for (double b = -1.25; b <= 10.0; b += 1.25) {
                Vec3 q = bad, d{0, 0, 0};
                q[(m + 1) % 3] = a;
                q[(m + 2) % 3] = b;
                d[m] = 1.0;
                rays.push_back({q, d});
            }
    std::mt19937 rng(73u);
    std::uniform_real_distribution<double> uni(-1.0, 1.0);
    for (int k = 0; k < 8; k++)  // through the voxel's centre region
        rays.push_back(
            {add(bad, Vec3{0.2 * uni(rng), 0.2 * uni(rng), 0.2 * uni(rng)}), Vec3{uni(rng), uni(rng), uni(rng)}});
    for (int k = 0; k < 60; k++) {
        const Vec3 d{uni(rng), uni(rng), uni(rng)};
        const Vec3 q = add(bad, Vec3{3 * uni(rng), 3 * uni(rng), 3 * uni(rng)});
        rays.push_back({q, d});
    }
    const Scene scene = ray_scene(beam, grid, rays);
    for (const Variant &v : variants_for(scene)) {
        SCOPED_TRACE(v.name);
        const Kernel kernel = reference::parse_kernel(v.model);
        const std::vector<double> ref = reference_values(with_zero, scene, kernel);
        const Projections got = forward(with_nan, scene, v);
        int far = 0, through = 0;
        for (size_t k = 0; k < rays.size(); k++) {
            const double dist = distance_to_line(bad, rays[k].q, rays[k].d);
            if (dist > 2.0) {
                far++;
                EXPECT_TRUE(std::isfinite(got.data[k])) << "ray " << k << " passes " << dist << " voxels away";
                EXPECT_NEAR(got.data[k], ref[k], 1e-5 * std::max(1.0, std::abs(ref[k]))) << "ray " << k;
            } else if (dist < 0.4) {
                through++;
                EXPECT_TRUE(std::isnan(got.data[k]))
                    << "ray " << k << " passes " << dist << " voxels from the NaN voxel: " << got.data[k];
            }
        }
        EXPECT_GT(far, 20);
        EXPECT_GT(through, 3);
    }
}

// Cone beam, a detector through the volume: each ray's segment ends at its
// pixel. A NaN voxel on a ray's line but beyond its pixel is outside that
// ray's segment (the reference gives a finite value); it must not reach the
// ray, even where adjacent rays (sharing a sampling loop) do sample there.
TEST(StiffValuesCone, NaNBeyondThePixelStaysOut) {
    VolumeGrid grid;
    grid.shape = {24, 8, 20};
    Volume with_nan = test::random_volume(grid.shape, 79u);
    Volume with_zero = with_nan;
    // Source far along -x; the detector's rows step along z and along x, so
    // row r's pixel lies at grid x = 2.3 + r: row 0 ends at 2.3, row 15 at 17.3.
    Scene s;
    s.name = "nan-beyond-pixel";
    s.beam = BeamKind::cone;
    s.volume = grid;
    s.detector = {16, 1};
    const Vec3 g_pix0{2.3, 3.5, 2.0};    // grid coordinates of row 0's pixel (off the planes)
    const Vec3 g_src{-200.0, 3.5, 9.5};  // far source, x drives every ray
    const Vec3 src = grid_point(grid, g_src);
    const Vec3 pix0 = grid_point(grid, g_pix0);
    const Vec3 v_step{1.0, 0.0, 1.0};  // mm per row (1 mm voxels)
    const Vec3 d = add(pix0, scale(v_step, 7.5));
    s.views.push_back({src[0], src[1], src[2], d[0], d[1], d[2], 0, 1, 0, v_step[0], v_step[1], v_step[2]});
    // the NaN voxel on row 0's line, beyond its pixel (grid x = 6)
    const Vec3 dir = sub(g_pix0, g_src);
    const double t = (6.0 - g_src[0]) / dir[0];
    const Vec3 at{6.0, g_src[1] + t * dir[1], g_src[2] + t * dir[2]};
    const int64_t bx = 6, by = int64_t(std::lround(at[1] - 0.5)), bz = int64_t(std::lround(at[2]));
    with_nan.at(bx, by, bz) = std::numeric_limits<float>::quiet_NaN();
    with_zero.at(bx, by, bz) = 0.0f;
    for (const Variant &v : variants_for(s)) {
        SCOPED_TRACE(v.name);
        const Kernel kernel = reference::parse_kernel(v.model);
        const std::vector<double> ref_nan = reference_values(with_nan, s, kernel);
        const std::vector<double> ref = reference_values(with_zero, s, kernel);
        ASSERT_TRUE(std::isfinite(ref_nan[0])) << "test geometry: the NaN lies beyond row 0's pixel";
        ASSERT_TRUE(std::isnan(reference::ray_integral_mm(with_nan, grid, src, sub(pix0, src), false, kernel)))
            << "test geometry: row 0's whole line (not its segment) meets the NaN voxel";
        const Projections got = forward(with_nan, s, v);
        for (int64_t row = 0; row < 16; row++) {
            if (!std::isfinite(ref_nan[size_t(row)])) continue;  // rays whose segment crosses it
            EXPECT_TRUE(std::isfinite(got.at(0, row, 0)))
                << "row " << row << ": the NaN voxel (" << bx << "," << by << "," << bz
                << ") lies outside this ray's source-to-pixel segment, got " << got.at(0, row, 0)
                << ", the reference gives " << ref_nan[size_t(row)];
            EXPECT_NEAR(got.at(0, row, 0), ref[size_t(row)], 1e-5 * std::max(1.0, std::abs(ref[size_t(row)])))
                << "row " << row;
        }
    }
}

std::string beam_param_name(const ::testing::TestParamInfo<BeamKind> &i) {
    return test::beam_name(i.param);
}
INSTANTIATE_TEST_SUITE_P(Beams, StiffAxis, ::testing::Values(BeamKind::cone, BeamKind::parallel), beam_param_name);
INSTANTIATE_TEST_SUITE_P(Beams, StiffTie, ::testing::Values(BeamKind::cone, BeamKind::parallel), beam_param_name);
INSTANTIATE_TEST_SUITE_P(Beams, StiffGrazing, ::testing::Values(BeamKind::cone, BeamKind::parallel), beam_param_name);
INSTANTIATE_TEST_SUITE_P(Beams, StiffValues, ::testing::Values(BeamKind::cone, BeamKind::parallel), beam_param_name);

}  // namespace
