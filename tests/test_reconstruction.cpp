// Reconstruction: CGLS against the least-squares solution computed here in
// double (explicit matrix from the reference Algorithm 1, Cholesky); SIRT,
// OS-SART and SART stay finite and reduce the residual where rays miss the
// volume and voxels are never hit; FDK of a uniform ball's exact projections
// (chords computed here) recovers the ball; the ramp filter's response
// against |f| at the band edges; subsets cover every view once.
#include <gtest/gtest.h>

#include "gjp/backward.h"
#include "gjp/error.h"
#include "gjp/reconstruction.h"
#include "reference/algorithm1.h"
#include "test_util.h"

namespace gjp {
namespace {

using namespace test::vec3;

// Lower-triangular L with L L^T = M (n x n, row-major); false if not positive definite.
bool cholesky(std::vector<double> &m, int n) {
    for (int j = 0; j < n; j++) {
        double d = m[size_t(j * n + j)];
        for (int k = 0; k < j; k++) d -= m[size_t(j * n + k)] * m[size_t(j * n + k)];
        if (!(d > 0.0)) return false;
        m[size_t(j * n + j)] = std::sqrt(d);
        for (int i = j + 1; i < n; i++) {
            double s = m[size_t(i * n + j)];
            for (int k = 0; k < j; k++) s -= m[size_t(i * n + k)] * m[size_t(j * n + k)];
            m[size_t(i * n + j)] = s / m[size_t(j * n + j)];
        }
    }
    return true;
}

std::vector<double> cholesky_solve(const std::vector<double> &l, int n, std::vector<double> b) {
    for (int i = 0; i < n; i++) {
        for (int k = 0; k < i; k++) b[size_t(i)] -= l[size_t(i * n + k)] * b[size_t(k)];
        b[size_t(i)] /= l[size_t(i * n + i)];
    }
    for (int i = n - 1; i >= 0; i--) {
        for (int k = i + 1; k < n; k++) b[size_t(i)] -= l[size_t(k * n + i)] * b[size_t(k)];
        b[size_t(i)] /= l[size_t(i * n + i)];
    }
    return b;
}

// A tiny cone scene: 4 x 3 x 2 voxels, 16 x 7 detector, 12 views. (16 rows:
// the matched backprojector's CPU schedule reads rows in vectors of 16.)
Scene tiny_cone_scene() {
    Scene s;
    s.name = "tiny";
    s.beam = BeamKind::cone;
    s.volume.shape = {4, 3, 2};
    s.volume.spacing = {1.0, 1.2, 0.9};
    s.detector = {16, 7};
    s.views = circular_cone_rows(30.0, 60.0, 1.9, 0.6, 12);
    return s;
}

TEST(Cgls, ReachesTheLeastSquaresSolution) {
    const Scene s = tiny_cone_scene();
    const int n = int(s.volume.voxels());
    // The explicit system matrix, column by column, from the double reference.
    std::vector<std::vector<double>> columns;
    for (int j = 0; j < n; j++) {
        Volume e(s.volume.shape, 0.0f);
        e.data[size_t(j)] = 1.0f;
        const Projections c = reference_forward(e, s, Model::gjp_lin);
        columns.emplace_back(c.data.begin(), c.data.end());
    }
    const size_t m = columns[0].size();
    // Inconsistent data (random, not in A's range): the least-squares
    // solution differs from any volume that produced them.
    Projections b(s.n_angles(), s.detector.rows, s.detector.cols);
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> dist(0.0f, 2.0f);
    for (float &x : b.data) x = dist(rng);
    std::vector<double> normal(size_t(n * n)), rhs(size_t(n), 0.0);
    for (int i = 0; i < n; i++) {
        for (size_t r = 0; r < m; r++) rhs[size_t(i)] += columns[size_t(i)][r] * double(b.data[r]);
        for (int j = 0; j < n; j++) {
            double d = 0.0;
            for (size_t r = 0; r < m; r++) d += columns[size_t(i)][r] * columns[size_t(j)][r];
            normal[size_t(i * n + j)] = d;
        }
    }
    ASSERT_TRUE(cholesky(normal, n)) << "A^T A is singular for this scene";
    const std::vector<double> x_ls = cholesky_solve(normal, n, rhs);

    const ProjectorPair op(s, find_variant({Model::gjp_lin, s.beam}),
                           find_variant({Model::gjp_lin, s.beam, Backend::cpu, Direction::backward}));
    ASSERT_TRUE(op.matched());
    IterativeOptions o;
    // At most n steps in exact arithmetic; a few more absorb float rounding.
    o.iterations = 2 * n;
    std::vector<double> residuals;
    o.progress = [&](const IterationReport &r) { residuals.push_back(r.residual); };
    const IterativeResult r = cgls(op, b, o);
    double num = 0.0, den = 0.0;
    for (int j = 0; j < n; j++) {
        num +=
            (double(r.volume.data[size_t(j)]) - x_ls[size_t(j)]) * (double(r.volume.data[size_t(j)]) - x_ls[size_t(j)]);
        den += x_ls[size_t(j)] * x_ls[size_t(j)];
    }
    // float32 pipelines: A agrees with the reference to ~1e-6; CGLS in float
    // reaches the solution to a few condition numbers times that.
    EXPECT_LT(std::sqrt(num / den), 1e-3);
    ASSERT_FALSE(residuals.empty());
    // The CGLS residual norm never increases (it minimises ||b - Ax|| over
    // growing Krylov spaces).
    for (size_t i = 1; i < residuals.size(); i++) EXPECT_LE(residuals[i], residuals[i - 1] * (1.0 + 1e-4)) << i;
}

// The native layout (plan.h) is z fastest with a zero border, index
// written out here, and the native operators give exactly what the
// file-layout ones do, also for the column-shared form, whose native volume
// has a z margin, and on a subset of the views.
TEST(ProjectorPair, NativeLayoutIsZFastestAndProjectsAsTheFileLayout) {
    const Scene scenes[] = {tiny_cone_scene(), test::subset_of_named("S64", {0, 37, 90})};
    for (const Scene &s : scenes) {
        const Variant &f = find_variant({Model::gjp_lin, s});
        SCOPED_TRACE(f.name);
        const ProjectorPair op(s, f, find_variant({Model::gjp_lin, s.beam, Backend::cpu, Direction::backward}));
        const NativeLayout &layout = op.layout();
        ASSERT_TRUE(layout.order.is_identity());  // a scan about z
        const auto &n = s.volume.shape;
        const int64_t ez = n[2] + layout.low_z + 1;
        for (uint32_t seed : {3u, 4u}) {
            const Volume v = test::random_volume(n, seed);
            const std::vector<float> native = layout.from_volume(v);
            ASSERT_EQ(native.size(), size_t((n[0] + 2) * (n[1] + 2) * ez));
            double border = 0.0;
            for (size_t i = 0; i < native.size(); i++) border += std::fabs(native[i]);
            for (int64_t ix = 0; ix < n[0]; ix++)
                for (int64_t iy = 0; iy < n[1]; iy++)
                    for (int64_t iz = 0; iz < n[2]; iz++) {
                        const float value = native[size_t(((ix + 1) * (n[1] + 2) + iy + 1) * ez + iz + layout.low_z)];
                        ASSERT_EQ(value, v.at(ix, iy, iz));
                        border -= std::fabs(value);
                    }
            EXPECT_EQ(border, 0.0);  // nothing outside the interior
            EXPECT_EQ(layout.to_volume(native.data()).data, v.data);
            for (const ViewSubset &views : {ViewSubset{1}, all_views(s.n_angles())}) {
                Projections p(int64_t(views.size()), s.detector.rows, s.detector.cols);
                op.forward(native.data(), views, p.data.data());
                EXPECT_EQ(p.data, op.forward(v, views).data);
                std::vector<float> back = layout.zeros();
                op.backward(p.data.data(), views, back.data());
                EXPECT_EQ(layout.to_volume(back.data()).data, op.backward(p, views).data);
            }
        }
    }
}

TEST(Cgls, RefusesAnUnmatchedPair) {
    const Scene s = tiny_cone_scene();
    const ProjectorPair op(s, find_variant({Model::gjp_lin, s.beam}),
                           find_variant({Model::voxel_driven, s.beam, Backend::cpu, Direction::backward}));
    EXPECT_FALSE(op.matched());
    const Projections b(s.n_angles(), s.detector.rows, s.detector.cols, 1.0f);
    EXPECT_THROW(cgls(op, b, IterativeOptions()), Error);
}

// Parallel beam, 16^3 voxels of 1 mm; the detector's 30 columns reach past
// the volume (those rays miss it) and its 16 rows of 0.5 mm cover only the
// middle 8 mm of z (the other voxels are never hit).
Scene partly_seen_scene() {
    Scene s;
    s.name = "partly-seen";
    s.beam = BeamKind::parallel;
    s.volume.shape = {16, 16, 16};
    s.detector = {16, 30};
    s.views = circular_parallel_rows(1.0, 0.5, 24);
    return s;
}

class IterativeMethod : public ::testing::TestWithParam<int64_t> {};  // subsets: 1 SIRT, 4 OS-SART, 24 SART

TEST_P(IterativeMethod, ResidualFallsAndStaysFiniteWhereRaysMissAndVoxelsAreUnseen) {
    const Scene s = partly_seen_scene();
    const ProjectorPair op(s, find_variant({Model::gjp_lin, s.beam}),
                           find_variant({Model::gjp_lin, s.beam, Backend::cpu, Direction::backward}));
    Volume truth = test::random_volume(s.volume.shape, 11u);
    const Projections b = op.forward(truth);
    IterativeOptions o;
    o.iterations = 6;
    o.subsets = GetParam();
    o.nonnegative = true;
    o.exact_residual = true;
    const IterativeResult r = o.subsets == 1 ? sirt(op, b, o) : os_sart(op, b, o);
    ASSERT_EQ(r.history.size(), 6u);
    double b_norm = 0.0;
    for (float v : b.data) b_norm += double(v) * double(v);
    b_norm = std::sqrt(b_norm);
    EXPECT_LT(r.history[0].residual, b_norm);  // the first update already helps
    // The residual the sweep measures on its way (the default): for SIRT,
    // one subset, it is the exact residual of the iterate before, starting
    // from ||b|| (x = 0); the volumes do not depend on how it is measured.
    o.exact_residual = false;
    const IterativeResult sweep = o.subsets == 1 ? sirt(op, b, o) : os_sart(op, b, o);
    EXPECT_EQ(sweep.volume.data, r.volume.data);
    if (o.subsets == 1) {
        EXPECT_NEAR(sweep.history[0].residual, b_norm, 1e-5 * b_norm);
        for (size_t i = 1; i < sweep.history.size(); i++)
            EXPECT_NEAR(sweep.history[i].residual, r.history[i - 1].residual, 1e-5 * b_norm) << i;
    }
    for (size_t i = 1; i < sweep.history.size(); i++)
        EXPECT_LT(sweep.history[i].residual, sweep.history[i - 1].residual) << "sweep, iteration " << i + 1;
    for (size_t i = 0; i < r.history.size(); i++) {
        ASSERT_TRUE(std::isfinite(r.history[i].residual));
        if (i > 0) {
            EXPECT_LT(r.history[i].residual, r.history[i - 1].residual) << "iteration " << i + 1;
        }
    }
    for (int64_t iz = 0; iz < 16; iz++)
        for (int64_t iy = 0; iy < 16; iy++)
            for (int64_t ix = 0; ix < 16; ix++) {
                const float v = r.volume.at(ix, iy, iz);
                ASSERT_TRUE(std::isfinite(v));
                ASSERT_GE(v, 0.0f);
                // z of voxel centres: iz - 7.5 mm; rows see |z| < 4 mm plus one
                // voxel of interpolation: layers with |z| > 5 are never hit.
                if (std::abs(double(iz) - 7.5) > 5.0) {
                    EXPECT_EQ(v, 0.0f) << ix << "," << iy << "," << iz;
                }
            }
}

INSTANTIATE_TEST_SUITE_P(Subsets, IterativeMethod, ::testing::Values(int64_t(1), int64_t(4), int64_t(24)),
                         [](const auto &info) {
                             return info.param == 1    ? std::string("sirt")
                                    : info.param == 24 ? std::string("sart")
                                                       : std::string("os_sart_4");
                         });

// Past the memory budget for float32 column sums SART keeps them in
// bfloat16, and past it for 16 bits recomputes them per view. Recomputed
// sums are the kept ones exactly (from the second sweep on, under the dust
// floor found on the first); 16-bit ones (within 0.2%) change the
// step per voxel a little, so the reconstruction a little.
TEST(Iterative, ColumnSumsKeptInSixteenBitsOrRecomputedGiveTheSameReconstruction) {
    const Scene s = partly_seen_scene();
    const ProjectorPair op(s, find_variant({Model::gjp_lin, s.beam}),
                           find_variant({Model::gjp_lin, s.beam, Backend::cpu, Direction::backward}));
    const Volume truth = test::random_volume(s.volume.shape, 21u);
    const Projections b = op.forward(truth);
    IterativeOptions o;
    o.iterations = 3;
    o.subsets = s.n_angles();
    const double float32_bytes = 4.0 * double(truth.voxels()) * double(o.subsets);
    o.column_sums_budget_bytes = float32_bytes;
    const IterativeResult kept = os_sart(op, b, o);
    o.column_sums_budget_bytes = 0.75 * float32_bytes;
    const IterativeResult sixteen = os_sart(op, b, o);
    o.column_sums_budget_bytes = 0.25 * float32_bytes;
    const IterativeResult recomputed = os_sart(op, b, o);
    EXPECT_EQ(kept.column_sums, "float32");
    EXPECT_EQ(sixteen.column_sums, "bfloat16");
    EXPECT_EQ(recomputed.column_sums, "recomputed");
    EXPECT_EQ(recomputed.volume.data, kept.volume.data);
    const double change = relative_l2(kept.volume, sixteen.volume);
    EXPECT_GT(change, 0.0);
    EXPECT_LT(change, 2e-3);
}

TEST(Iterative, TimeLimitStopsAfterTheFirstIteration) {
    const Scene s = partly_seen_scene();
    const ProjectorPair op(s, find_variant({Model::gjp_lin, s.beam}),
                           find_variant({Model::gjp_lin, s.beam, Backend::cpu, Direction::backward}));
    const Projections b = op.forward(test::random_volume(s.volume.shape, 5u));
    IterativeOptions o;
    o.iterations = 50;
    o.time_limit_s = 1e-9;
    const IterativeResult r = sirt(op, b, o);
    EXPECT_EQ(r.history.size(), 1u);
    EXPECT_TRUE(r.stopped_by_time_limit);
}

TEST(Iterative, RejectsBadOptionsAndMeasurements) {
    const Scene s = partly_seen_scene();
    const ProjectorPair op(s, find_variant({Model::gjp_lin, s.beam}),
                           find_variant({Model::gjp_lin, s.beam, Backend::cpu, Direction::backward}));
    Projections b(s.n_angles(), s.detector.rows, s.detector.cols, 1.0f);
    IterativeOptions o;
    o.relaxation = 2.5;
    EXPECT_THROW(sirt(op, b, o), Error);
    o = IterativeOptions();
    o.subsets = 25;
    EXPECT_THROW(os_sart(op, b, o), Error);
    o = IterativeOptions();
    b.data[3] = std::nanf("");
    EXPECT_THROW(sirt(op, b, o), Error);
    EXPECT_THROW(sirt(op, Projections(2, 16, 30), o), Error);
}

// Exact cone-beam projections of a uniform ball (density 1 per mm, radius R
// mm, centred at c): the chord 2 sqrt(R^2 - d^2) of each source-to-pixel
// line at distance d from c (the ball lies between source and detector).
Projections ball_projections(const Scene &s, Vec3 c, double R) {
    Projections p(s.n_angles(), s.detector.rows, s.detector.cols);
    for (int64_t k = 0; k < s.n_angles(); k++) {
        const GeometryRow &g = s.views[size_t(k)];
        const Vec3 a{g[0], g[1], g[2]}, d{g[3], g[4], g[5]}, u{g[6], g[7], g[8]}, v{g[9], g[10], g[11]};
        for (int64_t row = 0; row < s.detector.rows; row++)
            for (int64_t col = 0; col < s.detector.cols; col++) {
                const Vec3 pixel = add(d, add(scale(u, double(col) - 0.5 * double(s.detector.cols - 1)),
                                              scale(v, double(row) - 0.5 * double(s.detector.rows - 1))));
                const Vec3 dir = unit(sub(pixel, a));
                const Vec3 ac = sub(c, a);
                const Vec3 normal = sub(ac, scale(dir, dot(ac, dir)));
                const double d2 = dot(normal, normal);
                p.at(k, row, col) = d2 < R * R ? float(2.0 * std::sqrt(R * R - d2)) : 0.0f;
            }
    }
    return p;
}

TEST(Fdk, RecoversAUniformBall) {
    // S64's geometry with every third view (120 over 360 degrees): enough
    // angular sampling for a 20 mm ball (pi R / du ~ 31 views needed).
    std::vector<int> every_third;
    for (int k = 0; k < 360; k += 3) every_third.push_back(k);
    const Scene s = test::subset_of_named("S64", every_third);
    const Vec3 centre{3.0, -2.0, 1.0};
    const double R = 20.0;
    const Projections p = ball_projections(s, centre, R);
    FdkOptions o;
    o.window = FilterWindow::ram_lak;
    const Volume x = fdk(p, s, o);
    // Inside the ball, at least 3 mm from its surface, and outside it by 3 mm
    // (within the field of view): FDK is exact for the mid-plane and the
    // 5-degree half cone angle keeps its approximation error near 1%; the
    // pixel (2 mm at the detector, ~1 mm at the axis) and voxel sampling
    // smooth the edge over ~2 mm.
    double inside_sum = 0.0, inside_sq = 0.0, outside_max = 0.0;
    int64_t inside_n = 0;
    for (int64_t iz = 0; iz < 64; iz++)
        for (int64_t iy = 0; iy < 64; iy++)
            for (int64_t ix = 0; ix < 64; ix++) {
                const Vec3 q = test::grid_point(s.volume, {double(ix), double(iy), double(iz)});
                const double r = norm(sub(q, centre));
                const double v = x.at(ix, iy, iz);
                ASSERT_TRUE(std::isfinite(v));
                if (r < R - 3.0) {
                    inside_sum += v;
                    inside_sq += (v - 1.0) * (v - 1.0);
                    inside_n++;
                } else if (r > R + 3.0 && r < R + 10.0) {
                    outside_max = std::max(outside_max, std::abs(v));
                }
            }
    ASSERT_GT(inside_n, 1000);
    EXPECT_NEAR(inside_sum / double(inside_n), 1.0, 0.02);
    EXPECT_LT(std::sqrt(inside_sq / double(inside_n)), 0.05);
    EXPECT_LT(outside_max, 0.1);
}

TEST(Fdk, FieldOfViewOfACircularScanIsACylinderWithCones) {
    std::vector<int> views;
    for (int k = 0; k < 360; k += 10) views.push_back(k);
    const Scene s = test::subset_of_named("S64", views);
    const std::vector<uint8_t> fov = field_of_view(s);
    // The detector spans +-(32 * du) at SDD: the central ray's neighbours
    // reach radius 31.5 * du * SOD / SDD ~ 31.6 mm at the axis, so the centre
    // is in and the corners of the mid-plane are out.
    auto at = [&](int64_t ix, int64_t iy, int64_t iz) { return fov[size_t((iz * 64 + iy) * 64 + ix)]; };
    EXPECT_EQ(at(32, 32, 32), 1);
    EXPECT_EQ(at(0, 0, 32), 0);
    EXPECT_EQ(at(63, 63, 32), 0);
    EXPECT_EQ(at(32, 2, 32), 1);  // 29.5 mm off the axis: inside
}

TEST(RampFilter, ResponseFollowsTheRampAtTheBandEdges) {
    const double tau = 0.8;
    const int padded = 512;
    const std::vector<double> h = ramp_response(padded, tau, FilterWindow::ram_lak);
    ASSERT_EQ(h.size(), size_t(padded / 2 + 1));
    // Sampled band-limited ramp: H(0) = tau (1/(4 tau^2) - (2/(pi^2 tau^2))
    // sum_{odd n < P/2} 1/n^2) -> 0, and H(Nyquist) -> 1 / (2 tau) = |f|, with
    // the tail of sum 1/n^2 (~ 1/P) as the error.
    EXPECT_NEAR(h[0], 0.0, 2.0 / (M_PI * M_PI * tau) / double(padded / 2));
    EXPECT_NEAR(h.back(), 1.0 / (2.0 * tau), 2.0 / (M_PI * M_PI * tau) / double(padded / 2));
    EXPECT_NEAR(h[size_t(padded / 4)], 1.0 / (4.0 * tau), 0.01 / tau);  // half the Nyquist frequency
    const std::vector<double> hann = ramp_response(padded, tau, FilterWindow::hann);
    EXPECT_NEAR(hann.back(), 0.0, 1e-12);
    EXPECT_NEAR(hann[size_t(padded / 4)], 0.5 * h[size_t(padded / 4)], 1e-12);
    EXPECT_EQ(ramp_padded_length(100), 256);
    EXPECT_THROW(parse_filter_window("box"), Error);
}

TEST(Subsets, CoverEveryViewOnce) {
    for (int64_t n : {1, 4, 7, 24}) {
        const std::vector<ViewSubset> subsets = ordered_subsets(24, n);
        ASSERT_EQ(int64_t(subsets.size()), n);
        std::vector<int> seen(24, 0);
        for (const ViewSubset &sub : subsets)
            for (int64_t k : sub) seen[size_t(k)]++;
        for (int c : seen) EXPECT_EQ(c, 1);
    }
    EXPECT_THROW(ordered_subsets(24, 0), Error);
}

}  // namespace
}  // namespace gjp
