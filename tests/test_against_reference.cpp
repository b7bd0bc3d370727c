// Every built-in variant against the independent double-precision reference
// of its model (tests/reference/: Algorithm 1 for gjp-*, Siddon for pencil*)
// on random volumes and on the Shepp-Logan phantom.
//
// Tolerance: relative l2 <= 1e-5. The variants compute in float32: a ray
// accumulates ~N (16..64 here) samples of O(1) values, so the relative
// rounding of a ray sum is about sqrt(N) * 6e-8 ~ 5e-7; the float32 geometry
// (grid coordinates of up to a few hundred voxels) places sampling points
// with a position error below ~1e-6 voxel, which times the volume gradient
// (O(1) per voxel for uniform random values) adds ~1e-6 relative. Together
// that is a few 1e-6 at worst, so 1e-5 leaves room. A wrong neighbour, a
// wrong weight, a swapped axis or a missed edge sample changes a ray by a
// good fraction of one voxel's value, i.e. >= 1e-3 relative over the stack.
#include <cmath>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "algorithm1.h"
#include "gjp/cross_validation.h"
#include "gjp/error.h"
#include "gjp/forward.h"
#include "gjp/phantom.h"
#include "siddon.h"
#include "test_util.h"

namespace {

using namespace gjp;
constexpr double kTolerance = 1e-5;

// Relative l2 computed in double (test::rel_l2), so that the test does not
// rest on gjp::compare alone.
using test::rel_l2;

enum class Content { random, phantom };

struct Case {
    Scene scene;
    Volume volume;
};

// The pencil-beam models are discontinuous where a ray runs exactly along a
// voxel boundary plane (Siddon credits one side, the slab form half to each,
// float rounding either): the small scene has such rays (parallel beam, row
// 9 at z = 6.5 voxels), so the pencil models see it with its detector
// shifted off those planes.
bool tie_sensitive(Model model) {
    return model == Model::pencil || model == Model::pencil_2x2;
}

// Scenes and volumes, built once per process.
const Case &get_case(BeamKind beam, bool named, Content content, bool shifted = false) {
    static std::map<std::tuple<int, bool, int, bool>, Case> cache;
    const auto key = std::make_tuple(int(beam), named, int(content), shifted);
    auto it = cache.find(key);
    if (it != cache.end()) return it->second;
    Case c;
    // Views away from multiples of 45 degrees, 8 of the 360.
    const std::vector<int> keep{5, 50, 95, 140, 187, 230, 275, 322};
    c.scene = named ? test::subset_of_named(beam == BeamKind::cone ? "S64" : "P64", keep) : test::small_scene(beam);
    if (shifted)
        for (GeometryRow &g : c.scene.views) g[3] += 0.031, g[4] += 0.029, g[5] += 0.037;
    c.volume =
        content == Content::random ? test::random_volume(c.scene.volume.shape, 20240607u) : shepp_logan(c.scene.volume);
    return cache.emplace(key, std::move(c)).first->second;
}

const Projections &get_reference(BeamKind beam, bool named, Content content, Model model) {
    static std::map<std::tuple<int, bool, int, Model>, Projections> cache;
    const auto key = std::make_tuple(int(beam), named, int(content), model);
    auto it = cache.find(key);
    if (it != cache.end()) return it->second;
    const Case &c = get_case(beam, named, content, tie_sensitive(model));
    return cache.emplace(key, reference::reference_forward_any(c.volume, c.scene, model)).first->second;
}

class AgainstReference : public ::testing::TestWithParam<Variant> {
protected:
    void check(bool named, Content content) {
        const Variant &v = GetParam();
        if (v.backend == Backend::opencl && !opencl_available()) GTEST_SKIP() << "no OpenCL device";
        if (!reference::knows_model(v.model)) GTEST_SKIP() << "no reference for " << v.model;
        const Case &c = get_case(v.beam, named, content, tie_sensitive(v.model));
        const Projections &ref = get_reference(v.beam, named, content, v.model);
        double ref_norm = 0.0;
        for (float x : ref.data) ref_norm += double(x) * x;
        ASSERT_GT(ref_norm, 0.0) << "the reference projections are all zero: bad test scene";

        const Projections out = forward(c.volume, c.scene, v);
        ASSERT_EQ(out.n_angles, ref.n_angles);
        ASSERT_EQ(out.rows, ref.rows);
        ASSERT_EQ(out.cols, ref.cols);
        const Agreement a = compare(ref, out, kTolerance);
        std::cout << "[   info   ] " << v.name << " on " << c.scene.name << ": rel_l2 " << rel_l2(ref, out) << "\n";
        EXPECT_TRUE(a.pass) << v.name << " on " << c.scene.name << ": " << a.summary();
        EXPECT_LE(rel_l2(ref, out), kTolerance)
            << v.name << " on " << c.scene.name << "; worst pixel (angle " << a.worst_angle << ", row " << a.worst_row
            << ", col " << a.worst_col << "): reference " << ref.at(a.worst_angle, a.worst_row, a.worst_col)
            << ", variant " << out.at(a.worst_angle, a.worst_row, a.worst_col);
    }
};

TEST_P(AgainstReference, RandomSmallAnisotropic) {
    check(false, Content::random);
}
TEST_P(AgainstReference, PhantomSmallAnisotropic) {
    check(false, Content::phantom);
}
TEST_P(AgainstReference, RandomBenchmarkScene64) {
    check(true, Content::random);
}
TEST_P(AgainstReference, PhantomBenchmarkScene64) {
    check(true, Content::phantom);
}

INSTANTIATE_TEST_SUITE_P(Builtin, AgainstReference, ::testing::ValuesIn(builtin_variants()),
                         [](const ::testing::TestParamInfo<Variant> &info) {
                             return test::param_name(info.param.name);
                         });

TEST(Registry, HasCpuVariantsOfBothModelsAndBeams) {
    for (const Model model : {Model::gjp_lin, Model::gjp_spl})
        for (BeamKind beam : {BeamKind::cone, BeamKind::parallel}) {
            EXPECT_NO_THROW({
                const Variant &v = find_variant({model, beam});
                EXPECT_EQ(v.model, model);
                EXPECT_EQ(v.beam, beam);
                EXPECT_EQ(v.backend, Backend::cpu);
            }) << model
               << " " << to_string(beam);
        }
}

// The agreement measure itself: a stack scaled by 1 + 1e-3 is 1e-3 off.
TEST(Compare, MeasuresRelativeL2AndFailsBeyondTolerance) {
    Projections a(2, 3, 4), b(2, 3, 4);
    for (size_t i = 0; i < a.data.size(); i++) {
        a.data[i] = float(i + 1);
        b.data[i] = a.data[i] * 1.001f;
    }
    const Agreement same = compare(a, a, kTolerance);
    EXPECT_TRUE(same.pass);
    EXPECT_EQ(same.rel_l2, 0.0);
    const Agreement off = compare(a, b, kTolerance);
    EXPECT_FALSE(off.pass);
    EXPECT_NEAR(off.rel_l2, 1e-3, 1e-6);
    EXPECT_NEAR(off.max_abs, 24 * 1e-3, 1e-5);
    EXPECT_EQ(off.worst_angle, 1);
    EXPECT_EQ(off.worst_row, 2);
    EXPECT_EQ(off.worst_col, 3);
    Projections c(2, 3, 5);
    EXPECT_THROW(compare(a, c, kTolerance), Error);
    Projections n = a;
    n.data[7] = std::nanf("");
    EXPECT_FALSE(compare(a, n, 1.0).pass) << "a NaN must never pass";
}

}  // namespace
