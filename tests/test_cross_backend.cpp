// Each CPU-SIMD variant against its OpenCL twin (same model and beam) on the
// 64^3 benchmark scene, with the cylinder and with the Shepp-Logan phantom.
//
// Tolerance: relative l2 <= 1e-5. Both run the same float32 algorithm; they
// differ only in how the compilers contract and reorder the arithmetic
// (fast-math, FMA contraction, vector vs scalar evaluation), which moves each
// sample by a few ulps and a ray sum of ~64 samples by ~1e-6 relative;
// The design notes measured ~4e-6 between host and host-opencl on PoCL. A
// disagreement in the algorithm (a neighbour, a weight, a clipped sample)
// shows as >= 1e-3.
#include <cmath>
#include <iostream>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "gjp/cross_validation.h"
#include "gjp/forward.h"
#include "gjp/phantom.h"
#include "test_util.h"

namespace {

using namespace gjp;

std::vector<Variant> cpu_variants() {
    std::vector<Variant> out;
    for (const Variant &v : builtin_variants())
        if (v.backend == Backend::cpu) out.push_back(v);
    return out;
}

// 16 of the 360 views, away from multiples of 45 degrees.
Scene scene_for(BeamKind beam) {
    std::vector<int> keep;
    for (int k = 0; k < 16; k++) keep.push_back(3 + 22 * k);
    return test::subset_of_named(beam == BeamKind::cone ? "S64" : "P64", keep);
}

class CrossBackend : public ::testing::TestWithParam<Variant> {
protected:
    void check(bool phantom) {
        if (!opencl_available()) GTEST_SKIP() << "no OpenCL device";
        const Variant &cpu = GetParam();
        // The OpenCL variant the registry picks on this machine (on a CPU
        // device, its twin with a vector of rays per work-item).
        const Variant *gpu = query_variant({cpu.model, cpu.beam, Backend::opencl});
        if (!gpu) GTEST_SKIP() << "no OpenCL twin of " << cpu.name << " was built";
        const Scene s = scene_for(cpu.beam);
        const Volume vol = phantom ? shepp_logan(s.volume) : cylinder(s.volume);
        const Projections a = forward(vol, s, cpu);
        const Projections b = forward(vol, s, *gpu);
        double norm = 0.0, diff = 0.0;
        ASSERT_EQ(a.data.size(), b.data.size());
        for (size_t i = 0; i < a.data.size(); i++) {
            norm += double(a.data[i]) * a.data[i];
            diff += (double(a.data[i]) - b.data[i]) * (double(a.data[i]) - b.data[i]);
        }
        ASSERT_GT(norm, 0.0);
        const Agreement ag = compare(a, b, 1e-5);
        std::cout << "[   info   ] " << cpu.name << " vs " << gpu->name << ": rel_l2 " << std::sqrt(diff / norm)
                  << "\n";
        EXPECT_TRUE(ag.pass) << cpu.name << " vs " << gpu->name << ": " << ag.summary();
        EXPECT_LE(std::sqrt(diff / norm), 1e-5) << cpu.name << " vs " << gpu->name;
    }
};

TEST_P(CrossBackend, Cylinder) {
    check(false);
}
TEST_P(CrossBackend, SheppLogan) {
    check(true);
}

INSTANTIATE_TEST_SUITE_P(Builtin, CrossBackend, ::testing::ValuesIn(cpu_variants()),
                         [](const ::testing::TestParamInfo<Variant> &info) {
                             return test::param_name(info.param.name);
                         });

}  // namespace
