// Analytic line integrals of the modified Shepp-Logan phantom (gjp/analytic.h):
// (a) chords of one ellipsoid against closed forms, (b) whole-phantom ray
// integrals against brute-force integration of the point function inside(),
// (c) agreement with the GJP projector of the rasterised phantom, (d) rays
// that miss the volume box.
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include <gtest/gtest.h>

#include "gjp/analytic.h"
#include "gjp/error.h"
#include "gjp/forward.h"
#include "gjp/phantom.h"
#include "gjp/registry.h"
#include "gjp/shepp_logan_table.h"
#include "test_util.h"

namespace {

using namespace gjp;
using namespace test::vec3;
using test::rel_l2;

// Where inside() puts an ellipsoid's centre: q = R n, so n = R^T (x0, y0, z0).
Vec3 world_centre(const Ellipsoid &e) {
    const std::array<double, 9> r = rotation(e);
    const Vec3 c{e.x0, e.y0, e.z0};
    return {r[0] * c[0] + r[3] * c[1] + r[6] * c[2], r[1] * c[0] + r[4] * c[1] + r[7] * c[2],
            r[2] * c[0] + r[5] * c[1] + r[8] * c[2]};
}

// A unit vector perpendicular to w.
Vec3 perpendicular(Vec3 w) {
    const Vec3 other = std::fabs(w[0]) < 0.9 ? Vec3{1, 0, 0} : Vec3{0, 1, 0};
    return unit(cross(w, other));
}

// (a) A sphere (rotated, off-centre): chord = 2 sqrt(R^2 - d^2) at distance d.
TEST(AnalyticChord, SphereClosedForm) {
    const double R = 0.55;
    for (const Ellipsoid &sphere : {Ellipsoid{1.0, R, R, R, 0.1, -0.2, 0.05, 0.0, 0.0, 0.0},
                                    Ellipsoid{1.0, R, R, R, 0.1, -0.2, 0.05, 30.0, 20.0, 40.0}}) {
        const Vec3 c = world_centre(sphere);
        for (const Vec3 &dir : {Vec3{1, 0, 0}, Vec3{0, 0, 1}, unit(Vec3{0.3, -0.7, 0.5}), unit(Vec3{-1, 1, 1})}) {
            const Vec3 side = perpendicular(dir);
            for (double d : {0.0, 0.1, 0.3, 0.5, 0.54, 0.549}) {
                const Vec3 through = add(c, scale(side, d));
                const double expected = 2.0 * std::sqrt(R * R - d * d);
                // Whole line, from a point well before the sphere, direction not unit.
                const Vec3 a = sub(through, scale(dir, 2.0));
                EXPECT_NEAR(ellipsoid_chord(sphere, a, scale(dir, 0.37), false), expected, 1e-12) << "d " << d;
                // Segment from outside to the centre plane: half the chord.
                EXPECT_NEAR(ellipsoid_chord(sphere, a, scale(dir, 2.0), true), 0.5 * expected, 1e-12) << "d " << d;
            }
            // A missing line gives 0; a tangent one 0 up to rounding (the
            // discriminant's rounding, ~1e-16, shows as its square root).
            EXPECT_EQ(ellipsoid_chord(sphere, add(c, scale(side, 0.6)), dir, false), 0.0);
            EXPECT_NEAR(ellipsoid_chord(sphere, add(c, scale(side, R)), dir, false), 0.0, 1e-7);
        }
    }
}

// (a) A rotated ellipsoid along its principal axes (rows of R in the world)
// through its centre: chords 2a, 2b, 2c.
TEST(AnalyticChord, EllipsoidPrincipalAxes) {
    const Ellipsoid e{1.0, 0.3, 0.5, 0.2, 0.22, -0.1, 0.05, -18.0, 25.0, 10.0};
    const std::array<double, 9> r = rotation(e);
    const Vec3 c = world_centre(e);
    const double axes[3] = {e.a, e.b, e.c};
    for (int i = 0; i < 3; i++) {
        const Vec3 axis{r[3 * i], r[3 * i + 1], r[3 * i + 2]};
        EXPECT_NEAR(ellipsoid_chord(e, sub(c, axis), scale(axis, 0.5), false), 2.0 * axes[i], 1e-12);
        // And the end points of that chord lie on inside()'s boundary.
        EXPECT_TRUE(inside(e, c[0] + 0.999 * axes[i] * axis[0], c[1] + 0.999 * axes[i] * axis[1],
                           c[2] + 0.999 * axes[i] * axis[2]));
        EXPECT_FALSE(inside(e, c[0] + 1.001 * axes[i] * axis[0], c[1] + 1.001 * axes[i] * axis[1],
                            c[2] + 1.001 * axes[i] * axis[2]));
    }
}

// (a) Through the world mapping: a sphere of normalised radius R on a cubic
// box of half width h, off centre, is a sphere of radius h R in mm.
TEST(AnalyticChord, SphereThroughWorldMapping) {
    VolumeGrid grid;
    grid.shape = {10, 10, 10};
    grid.spacing = {0.3, 0.3, 0.3};
    grid.offset = {1.0, 2.0, -3.0};
    const double h = 1.5, R = 0.4;
    const Ellipsoid sphere{0.7, R, R, R, 0.1, 0.2, -0.3, 10.0, 50.0, -20.0};
    const Vec3 c = add(grid.offset, scale(world_centre(sphere), h));
    const Vec3 dir = unit(Vec3{0.2, 0.9, -0.4});
    for (double d : {0.0, 0.25, 0.5}) {
        const Vec3 a = sub(add(c, scale(perpendicular(dir), d)), scale(dir, 10.0));
        const double expected = 0.7 * 2.0 * std::sqrt(h * R * h * R - d * d);
        EXPECT_NEAR(analytic_ray_integral(grid, a, scale(dir, 3.0), false, {sphere}), expected, 1e-12);
    }
}

// The phantom's point function in the world (mm): the sum of the densities
// of the ellipsoids that inside() says contain the point, 0 outside the box.
double phantom_value(const VolumeGrid &grid, const std::vector<Ellipsoid> &ells, Vec3 p) {
    Vec3 n{};
    for (int k = 0; k < 3; k++) {
        n[k] = (p[k] - grid.offset[k]) / (0.5 * double(grid.shape[k]) * grid.spacing[k]);
        if (std::fabs(n[k]) > 1.0) return 0.0;
    }
    double v = 0.0;
    for (const Ellipsoid &e : ells)
        if (inside(e, n[0], n[1], n[2])) v += e.density;
    return v;
}

// Midpoint rule over the part of a + t r in the box (and t in [0, 1] for a segment).
double brute_force(const VolumeGrid &grid, Vec3 a, Vec3 r, bool segment, int steps) {
    double t0 = segment ? 0.0 : -1e300, t1 = segment ? 1.0 : 1e300;
    for (int k = 0; k < 3; k++) {
        const double h = 0.5 * double(grid.shape[k]) * grid.spacing[k];
        double lo = (grid.offset[k] - h - a[k]) / r[k], hi = (grid.offset[k] + h - a[k]) / r[k];
        if (lo > hi) std::swap(lo, hi);
        t0 = std::max(t0, lo);
        t1 = std::min(t1, hi);
    }
    if (t1 <= t0) return 0.0;
    const std::vector<Ellipsoid> &ells = modified_shepp_logan();
    const double dt = (t1 - t0) / steps;
    double sum = 0.0;
    for (int i = 0; i < steps; i++) sum += phantom_value(grid, ells, add(a, scale(r, t0 + (i + 0.5) * dt)));
    return sum * dt * norm(r);
}

// (b) Random rays through the phantom on an anisotropic, off-centre grid and
// on S64's: analytic against 200000-step numeric integration. The midpoint
// rule errs by under one step (1e-5 of the chord) at each of the ~10-20
// boundaries a ray crosses, i.e. ~1e-4 relative at worst; 1e-3 leaves room.
TEST(AnalyticPhantom, RandomRaysAgainstBruteForce) {
    std::vector<VolumeGrid> grids = {test::small_grid(), named_scene("S64").volume};
    std::mt19937 rng(2016);
    std::uniform_real_distribution<double> uni(-1.0, 1.0);
    for (const VolumeGrid &grid : grids) {
        for (int ray = 0; ray < 6; ray++) {
            // A point in the inner part of the phantom, a random direction.
            Vec3 p{}, dir{};
            for (int k = 0; k < 3; k++) {
                const double h = 0.5 * double(grid.shape[k]) * grid.spacing[k];
                p[k] = grid.offset[k] + 0.4 * h * uni(rng);
                dir[k] = uni(rng);
            }
            dir = scale(unit(dir), 0.5 * (grid.spacing[0] * double(grid.shape[0])));
            // Odd rays: a segment from outside the box ending at p (clipping at t = 1).
            const bool segment = ray % 2 == 1;
            const Vec3 a = segment ? sub(p, scale(dir, 3.0)) : p;
            const Vec3 r = segment ? scale(dir, 3.0) : dir;
            const double exact = analytic_ray_integral(grid, a, r, segment);
            const double numeric = brute_force(grid, a, r, segment, 200000);
            ASSERT_GT(std::fabs(numeric), 1e-3);
            EXPECT_NEAR(exact, numeric, 1e-3 * std::fabs(numeric)) << "ray " << ray << " segment " << segment;
        }
    }
}

// (d) Rays that miss the volume box give exactly 0.
TEST(AnalyticPhantom, RayMissingTheBoxIsZero) {
    const VolumeGrid grid = test::small_grid();  // box: x 1.5 +- 10.8, y -2 +- 11, z 0.7 +- 10.4
    // A line above the top face, along x.
    EXPECT_EQ(analytic_ray_integral(grid, {0.0, -2.0, 12.0}, {1.0, 0.0, 0.0}, false), 0.0);
    // A skew line passing beside the box.
    EXPECT_EQ(analytic_ray_integral(grid, {20.0, 20.0, 0.0}, {1.0, -0.2, 0.3}, false), 0.0);
    // A segment aimed at the centre that stops before the box.
    EXPECT_EQ(analytic_ray_integral(grid, {-60.0, -2.0, 0.7}, {40.0, 0.0, 0.0}, true), 0.0);
    // ... and the same segment continued through the box does see the phantom.
    EXPECT_GT(analytic_ray_integral(grid, {-60.0, -2.0, 0.7}, {120.0, 0.0, 0.0}, true), 1.0);
    // A cone scene whose detector is far off the volume.
    Scene s = test::small_scene(BeamKind::cone);
    for (GeometryRow &g : s.views) g[5] += 1000.0;
    const Projections p = analytic_projections(s, 2);
    for (float v : p.data) ASSERT_EQ(v, 0.0f);
}

// (c) The GJP projection of the rasterised phantom (5^3 samples per voxel)
// against the analytic projections (8 x 8 rays per pixel), 6 views of S64.
// Measured here: gjp-lin 0.0315, gjp-spl 0.0294; the phantom moved by one
// voxel along x: 0.146. The residual is the discretisation of a phantom with
// sharp edges on a 64^3 grid (partial-volume voxels along every ellipsoid
// surface, most of all the thin dense skull: density 1 - 0.8 over ~1.5
// voxels at N = 64) and the interpolation's blur, not a fault of the
// projector, so the bound sits a little above the measured values (0.04,
// under the 0.05 asked for). A one-voxel shift, a swapped axis or a wrong
// scale lands far above it; the shifted phantom must err at least 3x more.
TEST(AnalyticPhantom, AgreesWithGjpProjector) {
    const Scene scene = test::subset_of_named("S64", {0, 37, 90, 133, 211, 300});
    const Volume volume = shepp_logan(scene.volume, 5);
    const Projections exact = analytic_projections(scene, 8);
    const Projections lin = forward(volume, scene, find_variant({Model::gjp_lin, scene.beam}));
    const Projections spl = forward(volume, scene, find_variant({Model::gjp_spl, scene.beam}));
    Volume shifted(volume.shape);
    for (int64_t z = 0; z < volume.shape[2]; z++)
        for (int64_t y = 0; y < volume.shape[1]; y++)
            for (int64_t x = 1; x < volume.shape[0]; x++) shifted.at(x, y, z) = volume.at(x - 1, y, z);
    const Projections wrong = forward(shifted, scene, find_variant({Model::gjp_lin, scene.beam}));
    const double e_lin = rel_l2(exact, lin), e_spl = rel_l2(exact, spl), e_wrong = rel_l2(exact, wrong);
    std::printf("S64, 6 views: rel l2 vs analytic: gjp-lin %.4f, gjp-spl %.4f, shifted by one voxel %.4f\n", e_lin,
                e_spl, e_wrong);
    EXPECT_LT(e_lin, 0.04);
    EXPECT_LT(e_spl, 0.04);
    EXPECT_GT(e_wrong, 3.0 * e_lin);
}

// analytic_projections (vectorised, with its bundle culling) against
// analytic_ray_integral summed here ray by ray, cone and parallel, on the
// anisotropic off-centre grid of test::small_grid() (float output: 1e-6).
TEST(AnalyticPhantom, ProjectionsMatchRayIntegrals) {
    for (BeamKind beam : {BeamKind::cone, BeamKind::parallel}) {
        Scene scene = test::small_scene(beam);
        const int K = 3;
        const Projections p = analytic_projections(scene, K);
        double max_value = 0.0;
        for (float v : p.data) max_value = std::max(max_value, double(v));
        ASSERT_GT(max_value, 1.0);
        for (int64_t k = 0; k < scene.n_angles(); k += 5)
            for (int64_t row = 0; row < scene.detector.rows; row += 3)
                for (int64_t col = 0; col < scene.detector.cols; col += 2) {
                    const GeometryRow &g = scene.views[size_t(k)];
                    const Vec3 first{g[0], g[1], g[2]}, u{g[6], g[7], g[8]}, v{g[9], g[10], g[11]};
                    const Vec3 centre = scene.pixel_centre(k, double(row), double(col));
                    double sum = 0.0;
                    for (int jv = 0; jv < K; jv++)
                        for (int ju = 0; ju < K; ju++) {
                            const Vec3 q =
                                add(centre, add(scale(u, (ju + 0.5) / K - 0.5), scale(v, (jv + 0.5) / K - 0.5)));
                            sum += beam == BeamKind::cone
                                       ? analytic_ray_integral(scene.volume, first, sub(q, first), true)
                                       : analytic_ray_integral(scene.volume, q, first, false);
                        }
                    EXPECT_NEAR(p.at(k, row, col), sum / (K * K), 1e-6 * max_value)
                        << to_string(beam) << " view " << k << " row " << row << " col " << col;
                }
    }
}

// (c) for the parallel beam: P64, gjp-lin (measured 0.0208, see above).
TEST(AnalyticPhantom, AgreesWithGjpProjectorParallel) {
    const Scene scene = test::subset_of_named("P64", {0, 37, 90, 133, 211, 300});
    const Volume volume = shepp_logan(scene.volume, 5);
    const Projections exact = analytic_projections(scene, 8);
    const Projections lin = forward(volume, scene, find_variant({Model::gjp_lin, scene.beam}));
    const double e_lin = rel_l2(exact, lin);
    std::printf("P64, 6 views: rel l2 vs analytic: gjp-lin %.4f\n", e_lin);
    EXPECT_LT(e_lin, 0.04);
}

// Argument checks.
TEST(AnalyticPhantom, RejectsBadSubpixels) {
    EXPECT_THROW(analytic_projections(test::small_scene(BeamKind::cone), 0), Error);
}

}  // namespace
