// The voxel-driven backprojector against a direct double-precision
// evaluation of its definition, written here from the conventions' conventions:
// each voxel centre's ray from the source (cone) or along the beam
// (parallel) meets the detector plane at (col, row), found by solving
// source + t (p - source) = pixel00 + col u + row v (Cramer's rule); the
// projection is interpolated bilinearly with a zero exterior and weighed by
// (SOD / U)^2, U and SOD the voxel's and the volume centre's depth along the
// source-to-detector-centre axis.
#include <gtest/gtest.h>

#include "gjp/backward.h"
#include "gjp/error.h"
#include "gjp/plan.h"
#include "gjp/voxel_driven.h"
#include "test_util.h"

namespace gjp {
namespace {

using namespace test::vec3;

double det3(Vec3 a, Vec3 b, Vec3 c) {
    return dot(a, cross(b, c));
}

// (col, row) where the line q + t d meets the plane pixel00 + col u + row v.
bool detector_point(Vec3 q, Vec3 d, Vec3 pixel00, Vec3 u, Vec3 v, double &col, double &row) {
    // q + t d = pixel00 + col u + row v  ->  t d - col u - row v = pixel00 - q
    const Vec3 rhs = sub(pixel00, q), mu = scale(u, -1.0), mv = scale(v, -1.0);
    const double D = det3(d, mu, mv);
    if (D == 0.0) return false;
    col = det3(d, rhs, mv) / D;
    row = det3(d, mu, rhs) / D;
    return true;
}

double bilinear_zero_exterior(const Projections &p, int64_t k, double col, double row) {
    const double c0 = std::floor(col), r0 = std::floor(row);
    double sum = 0.0;
    for (int dr = 0; dr < 2; dr++)
        for (int dc = 0; dc < 2; dc++) {
            const int64_t c = int64_t(c0) + dc, r = int64_t(r0) + dr;
            if (c < 0 || r < 0 || c >= p.cols || r >= p.rows) continue;
            const double wc = dc ? col - c0 : 1.0 - (col - c0), wr = dr ? row - r0 : 1.0 - (row - r0);
            sum += wc * wr * double(p.at(k, r, c));
        }
    return sum;
}

Volume direct_voxel_driven(const Projections &p, const Scene &s) {
    Volume out(s.volume.shape);
    for (int64_t iz = 0; iz < s.volume.shape[2]; iz++)
        for (int64_t iy = 0; iy < s.volume.shape[1]; iy++)
            for (int64_t ix = 0; ix < s.volume.shape[0]; ix++) {
                const Vec3 x = test::grid_point(s.volume, {double(ix), double(iy), double(iz)});
                double sum = 0.0;
                for (int64_t k = 0; k < s.n_angles(); k++) {
                    const GeometryRow &g = s.views[size_t(k)];
                    const Vec3 a{g[0], g[1], g[2]}, d{g[3], g[4], g[5]}, u{g[6], g[7], g[8]}, v{g[9], g[10], g[11]};
                    const Vec3 pixel00 = sub(sub(d, scale(u, 0.5 * double(s.detector.cols - 1))),
                                             scale(v, 0.5 * double(s.detector.rows - 1)));
                    double col = 0, row = 0, weight = 1.0;
                    if (s.beam == BeamKind::cone) {
                        const Vec3 axis = unit(sub(d, a));
                        const double U = dot(sub(x, a), axis), sod = dot(sub(s.volume.offset, a), axis);
                        if (U <= 0.0) continue;
                        weight = (sod / U) * (sod / U);
                        if (!detector_point(a, sub(x, a), pixel00, u, v, col, row)) continue;
                    } else if (!detector_point(x, a, pixel00, u, v, col, row)) {
                        continue;
                    }
                    sum += weight * bilinear_zero_exterior(p, k, col, row);
                }
                out.at(ix, iy, iz) = float(sum);
            }
    return out;
}

using test::random_projections;

class VoxelDriven : public ::testing::TestWithParam<Variant> {};

TEST_P(VoxelDriven, MatchesDirectDoubleEvaluation) {
    const Variant &v = GetParam();
    if (v.backend == Backend::opencl && !opencl_available()) GTEST_SKIP() << "no OpenCL device";
    // The small off-centre anisotropic scene: its cone rays leave through the
    // top and bottom, so some voxels project off the detector (zero exterior).
    Scene s = test::small_scene(v.beam);
    // A tilted, shifted detector in some views: the general vector geometry.
    for (size_t k = 0; k < s.views.size(); k += 3) {
        s.views[k][3] += 1.7;
        s.views[k][5] -= 2.3;
        s.views[k][8] += 0.2 * s.views[k][6];
    }
    const Projections p = random_projections(s, 7u + uint32_t(v.beam));
    const Volume expected = direct_voxel_driven(p, s);
    VoxelDrivenBackprojector b(v, s, p);
    b.run();
    const Volume got = b.result();
    double num = 0.0, den = 0.0, worst = 0.0;
    for (size_t i = 0; i < got.data.size(); i++) {
        ASSERT_TRUE(std::isfinite(got.data[i])) << "voxel " << i;
        const double d = double(got.data[i]) - double(expected.data[i]);
        num += d * d;
        den += double(expected.data[i]) * double(expected.data[i]);
        worst = std::max(worst, std::abs(d));
    }
    // float32 projection of grid coordinates of size ~30 (relative 6e-8 each)
    // moves (col, row) by ~1e-5 pixel; the sum of 12 views rounds at ~1e-7.
    EXPECT_LT(std::sqrt(num / den), 2e-5);
    EXPECT_GT(den, 0.0);
}

std::vector<Variant> voxel_driven_variants() {
    std::vector<Variant> out;
    for (const Variant &v : builtin_variants(Direction::backward))
        if (v.model == Model::voxel_driven) out.push_back(v);
    return out;
}

INSTANTIATE_TEST_SUITE_P(Variants, VoxelDriven, ::testing::ValuesIn(voxel_driven_variants()),
                         [](const auto &info) { return test::param_name(info.param.name); });

TEST(VoxelDriven, EveryBeamAndBackendIsCompiled) {
    for (BeamKind beam : {BeamKind::cone, BeamKind::parallel})
        EXPECT_EQ(find_variant({Model::voxel_driven, beam, Backend::cpu, Direction::backward}).model,
                  Model::voxel_driven);
}

TEST(VoxelDriven, RejectsProjectionsOfTheWrongShape) {
    const Scene s = test::small_scene(BeamKind::cone);
    const Projections p(s.n_angles(), s.detector.rows + 1, s.detector.cols);
    try {
        VoxelDrivenBackprojector b(find_variant({Model::voxel_driven, s.beam, Backend::cpu, Direction::backward}), s,
                                   p);
        FAIL() << "no error";
    } catch (const Error &e) {
        EXPECT_TRUE(test::contains_ci(e.what(), "do not match")) << e.what();
    }
}

// The column-shared form (generators/voxel_driven.h) against the generic
// gather, on the scenes whose voxel lines along the rotation axis each
// project into one detector column: circular scans about z and about y
// (relabelled, so the plans and the backprojector run it in the pipelines'
// axes), cone and parallel, with a detector whose columns tilt within its
// plane (u gains a z part: the columns stay parallel to the axis). The same
// interpolation weights and sums, in another grouping: float rounding only.
TEST(VoxelDrivenColumnShared, EqualsTheGenericGatherOnCircularScans) {
    for (BeamKind beam : {BeamKind::cone, BeamKind::parallel})
        for (int shift : {0, 2}) {
            Scene s = test::small_scene(beam);
            for (size_t k = 0; k < s.views.size(); k += 2) s.views[k][8] += 0.1 * s.views[k][6];
            if (shift) s = test::rotate_axes(s, shift);
            SCOPED_TRACE(s.name);
            const Variant &form = find_variant({Model::voxel_driven, s, Backend::cpu, Direction::backward});
            const Variant &generic = find_variant({Model::voxel_driven, s.beam, Backend::cpu, Direction::backward});
            ASSERT_EQ(form.form, Form::column_shared) << form.name;
            ASSERT_EQ(generic.form, Form::generic);
            const Projections p = random_projections(s, 11u);
            VoxelDrivenBackprojector a(form, s, p), b(generic, s, p);
            a.run();
            b.run();
            EXPECT_LE(test::rel_l2(b.result().data, a.result().data), 1e-6);
            EXPECT_LE(test::rel_l2(BackwardPlan(generic, s).backward(p).data, BackwardPlan(form, s).backward(p).data),
                      1e-6);
            // And against the definition, in double.
            EXPECT_LE(test::rel_l2(direct_voxel_driven(p, s).data, a.result().data), 2e-5);
        }
}

// Where the detector's rows tilt out of the rotation axis, a voxel line
// crosses columns: the runtime keeps the generic gather, and the form itself
// refuses the scene with a message that says why.
TEST(VoxelDrivenColumnShared, IsNotUsedWhereVoxelLinesCrossColumns) {
    Scene s = test::small_scene(BeamKind::cone);
    for (size_t k = 0; k < s.views.size(); k += 3) s.views[k][9] += 0.05 * s.views[k][11];
    EXPECT_EQ(find_variant({Model::voxel_driven, s, Backend::cpu, Direction::backward}).form, Form::generic);
    const Variant *form = nullptr;
    for (const Variant &v : builtin_variants(Direction::backward))
        if (v.model == Model::voxel_driven && v.beam == s.beam && v.form == Form::column_shared) form = &v;
    ASSERT_NE(form, nullptr);
    const Projections p = random_projections(s, 5u);
    try {
        VoxelDrivenBackprojector b(*form, s, p);
        FAIL() << "no error";
    } catch (const Error &e) {
        EXPECT_TRUE(test::contains_ci(e.what(), "do not each project into one detector column")) << e.what();
    }
}

}  // namespace
}  // namespace gjp
