// The pencil-beam models (generators/pencil_algorithm.h and the Siddon
// reference, tests/reference/siddon.*): on a volume of ones every ray's value
// is its chord through the voxel box, computed here by the slab method in mm
// (test::chord_mm), whatever the direction; pencil-2x2 averages the chords of
// the pixel's four quarter-point rays. Each variant then agrees with the
// reference on a random volume (test_against_reference covers the phantom).
#include <gtest/gtest.h>

#include <cmath>

#include "gjp/forward.h"
#include "gjp/opencl_devices.h"
#include "siddon.h"
#include "test_util.h"

namespace gjp::test {
namespace {

using namespace vec3;

// Views from directions that make each axis drive (and ties broken by
// offsets), around the small anisotropic off-centre grid: 6 views, a 14 x 18
// detector of 2.1 x 1.7 mm pixels, some rays missing the box.
Scene oblique_scene(BeamKind beam) {
    Scene s;
    s.name = "oblique";
    s.beam = beam;
    s.volume = small_grid();
    s.detector = {14, 18};
    const Vec3 centre = s.volume.offset;
    const Vec3 dirs[] = {{1, 0.31, 0.17},   {-0.23, 1, 0.41},   {0.27, -0.36, 1},
                         {0.7, 0.6, -0.52}, {-0.4, -0.8, -0.9}, {0.05, 0.93, -0.11}};
    for (const Vec3 &d : dirs) {
        const Vec3 n = unit(d);
        const auto basis = normal_basis(n);
        const Vec3 u = scale(basis[0], 2.1), v = scale(basis[1], 1.7);
        GeometryRow g{};
        const Vec3 det = add(centre, add(scale(n, 40.0), {0.3, -0.2, 0.1}));
        const Vec3 first = beam == BeamKind::cone ? sub(centre, scale(n, 70.0)) : n;
        for (int k = 0; k < 3; k++) {
            g[k] = first[k];
            g[3 + k] = det[k];
            g[6 + k] = u[k];
            g[9 + k] = v[k];
        }
        s.views.push_back(g);
    }
    return s;
}

// Chord of the ray(s) of pixel (angle, row, col) through the box, averaged
// over sub x sub quarter points.
double expected_chord(const Scene &s, int64_t angle, int64_t row, int64_t col, int n_sub) {
    const GeometryRow &g = s.views[size_t(angle)];
    double acc = 0.0;
    for (int sr = 0; sr < n_sub; sr++)
        for (int sc = 0; sc < n_sub; sc++) {
            const double c = double(col) + (sc + 0.5) / n_sub - 0.5 - 0.5 * double(s.detector.cols - 1);
            const double r = double(row) + (sr + 0.5) / n_sub - 0.5 - 0.5 * double(s.detector.rows - 1);
            const Vec3 pix =
                add(Vec3{g[3], g[4], g[5]}, add(scale({g[6], g[7], g[8]}, c), scale({g[9], g[10], g[11]}, r)));
            const Vec3 first{g[0], g[1], g[2]};
            acc +=
                s.beam == BeamKind::cone ? chord_mm(s.volume, first, sub(pix, first)) : chord_mm(s.volume, pix, first);
        }
    return acc / double(n_sub * n_sub);
}

void expect_chords(const Projections &p, const Scene &s, int sub, double tol_mm) {
    int hits = 0;
    for (int64_t a = 0; a < p.n_angles; a++)
        for (int64_t row = 0; row < p.rows; row++)
            for (int64_t col = 0; col < p.cols; col++) {
                const double want = expected_chord(s, a, row, col, sub);
                hits += want > 0.0;
                ASSERT_NEAR(p.at(a, row, col), want, tol_mm) << "angle " << a << " row " << row << " col " << col;
            }
    EXPECT_GT(hits, 100) << "test geometry: too few rays hit the box";
}

// small_scene with its detector raised by 0.037 mm: there some quarter-point
// rays of pencil-2x2 run exactly along a z face of the box, a tie (half a
// layer or none, by rounding) that a chord test must avoid.
Scene circular_scene(BeamKind beam) {
    Scene s = small_scene(beam);
    for (GeometryRow &g : s.views) g[5] += 0.037;
    return s;
}

int sub_rays(Model model) {
    return model == Model::pencil_2x2 ? 2 : 1;
}

class SiddonReference : public ::testing::TestWithParam<std::tuple<BeamKind, Model>> {};

TEST_P(SiddonReference, OnesVolumeGivesChordLengths) {
    const auto [beam, model] = GetParam();
    for (const Scene &s : {oblique_scene(beam), circular_scene(beam)}) {
        SCOPED_TRACE(s.name);
        expect_chords(reference::siddon_forward(Volume(s.volume.shape, 1.0f), s, model), s, sub_rays(model), 1e-4);
    }
}

INSTANTIATE_TEST_SUITE_P(Models, SiddonReference,
                         ::testing::Combine(::testing::Values(BeamKind::cone, BeamKind::parallel),
                                            ::testing::Values(Model::pencil, Model::pencil_2x2)),
                         [](const auto &info) {
                             return beam_name(std::get<0>(info.param)) + "_" + param_name(std::get<1>(info.param));
                         });

std::vector<Variant> pencil_variants() {
    std::vector<Variant> out;
    for (const Variant &v : builtin_variants())
        if (v.model == Model::pencil || v.model == Model::pencil_2x2) out.push_back(v);
    return out;
}

class PencilVariant : public ::testing::TestWithParam<Variant> {
protected:
    void SetUp() override {
        if (GetParam().backend == Backend::opencl && !opencl_available()) GTEST_SKIP() << "no OpenCL device";
    }
};

// float32 lengths of a few tens of mm: 1e-4 mm is ~100 ulp, far below a
// wrong cell or a missed slab (>= 0.1 mm).
TEST_P(PencilVariant, OnesVolumeGivesChordLengths) {
    const Variant &v = GetParam();
    for (const Scene &s : {oblique_scene(v.beam), circular_scene(v.beam)}) {
        SCOPED_TRACE(s.name);
        expect_chords(forward(Volume(s.volume.shape, 1.0f), s, v), s, sub_rays(v.model), 1e-4);
    }
}

TEST_P(PencilVariant, AgreesWithSiddonOnRandomVolume) {
    const Variant &v = GetParam();
    const Scene s = oblique_scene(v.beam);
    const Volume vol = random_volume(s.volume.shape, 777u);
    EXPECT_LT(rel_l2(reference::siddon_forward(vol, s, v.model), forward(vol, s, v)), 1e-5) << v.name;
}

INSTANTIATE_TEST_SUITE_P(Builtin, PencilVariant, ::testing::ValuesIn(pencil_variants()),
                         [](const ::testing::TestParamInfo<Variant> &info) { return param_name(info.param.name); });

}  // namespace
}  // namespace gjp::test
