// The tuning knobs of the generator (gjp tune's sweep) change how a pipeline
// runs, never what it computes: the volume layouts at the boundary, and a
// variant with every knob away from its default (x-fastest volume, unrolled
// sampling loop with a tail, columns in parallel, 8-row vectors, ray groups
// of 16, the neighbours read by AVX2 gather instructions), and an OpenCL one
// with 16 rays per work-item, built for this test only, against the
// double-precision reference.
#include <gtest/gtest.h>

#include <HalideRuntime.h>

#include "algorithm1.h"
#include "gjp/cross_validation.h"
#include "gjp/forward.h"
#include "gjp/phantom.h"
#include "gjp/volume_layout.h"
#include "gjp_test_knobs.h"
#ifdef GJP_TEST_KNOBS_OPENCL
#include "gjp_test_knobs_opencl.h"
#endif
#include "test_util.h"

namespace {

using namespace gjp;

TEST(VolumeLayout, BothLayoutsHoldEveryVoxelAndAZeroBorder) {
    const Volume v = test::random_volume({5, 4, 3}, 77u);
    for (VolumeLayout layout : {VolumeLayout::z_fastest, VolumeLayout::x_fastest}) {
        const Halide::Runtime::Buffer<float> b = pipeline_volume(v, layout);
        const bool zf = layout == VolumeLayout::z_fastest;
        // Dimension 0 is the fastest in memory: z for the paper's layout, x for the file's.
        EXPECT_EQ(b.dim(0).extent(), zf ? 3 + 2 : 5 + 2);
        EXPECT_EQ(b.dim(2).extent(), zf ? 5 + 2 : 3 + 2);
        EXPECT_EQ(b.dim(0).stride(), 1);
        int nonzero_border = 0, mismatches = 0;
        for (int ix = -1; ix <= 5; ix++)
            for (int iy = -1; iy <= 4; iy++)
                for (int iz = -1; iz <= 3; iz++) {
                    const float got = zf ? b(iz, iy, ix) : b(ix, iy, iz);
                    const bool inside = ix >= 0 && ix < 5 && iy >= 0 && iy < 4 && iz >= 0 && iz < 3;
                    if (!inside) nonzero_border += got != 0.0f;
                    else mismatches += got != v.at(ix, iy, iz);
                }
        EXPECT_EQ(nonzero_border, 0);
        EXPECT_EQ(mismatches, 0);
    }
}

TEST(VolumeLayout, ReadFromTheVolumeArgumentsName) {
    VolumeLayout layout = VolumeLayout::x_fastest;
    ASSERT_TRUE(volume_layout_of_argument("volume", &layout));
    EXPECT_EQ(layout, VolumeLayout::z_fastest);
    ASSERT_TRUE(volume_layout_of_argument("volume_x_fastest", &layout));
    EXPECT_EQ(layout, VolumeLayout::x_fastest);
    EXPECT_FALSE(volume_layout_of_argument("geometry", &layout));
    EXPECT_EQ(volume_layout_of(gjp_test_knobs_metadata()), VolumeLayout::x_fastest);
    EXPECT_EQ(volume_layout_of(find_variant({Model::gjp_lin, BeamKind::cone}).metadata()), VolumeLayout::z_fastest);
}

// An anisotropic box and detector (test::small_scene: 20 rows, so the last
// vector of 16 rows is short) with views of every driving axis, and the S64
// phantom on views away from multiples of 45 degrees, against the reference.
void expect_agrees_with_the_reference(const Variant &v) {
    const Scene small = test::small_scene(BeamKind::cone);
    const Scene s64 = test::subset_of_named("S64", {5, 50, 95, 140, 187, 230, 275, 322});
    for (const Scene *scene : {&small, &s64}) {
        const Volume volume =
            scene == &small ? test::random_volume(scene->volume.shape, 99u) : shepp_logan(scene->volume);
        const Projections ref = reference_forward(volume, *scene, Model::gjp_lin);
        const Projections out = forward(volume, *scene, v);
        const Agreement a = compare(ref, out, 1e-5);
        EXPECT_TRUE(a.pass) << v.name << ", " << scene->name << ": " << a.summary();
        EXPECT_LE(test::rel_l2(ref, out), 1e-5) << v.name << ", " << scene->name;
    }
}

TEST(TuningKnobs, VariantWithEveryKnobMovedAgreesWithTheReference) {
    Variant v = find_variant({Model::gjp_lin, BeamKind::cone});
    v.name = "gjp_test_knobs";
    v.argv = gjp_test_knobs_argv;
    v.metadata = gjp_test_knobs_metadata;
    v.target = gjp_test_knobs_metadata()->target;
    expect_agrees_with_the_reference(v);
}

#ifdef GJP_TEST_KNOBS_OPENCL
TEST(TuningKnobs, OpenClVectorsOfRaysPerWorkItemAgreeWithTheReference) {
    if (!opencl_available()) GTEST_SKIP() << "no OpenCL device";
    Variant v = find_variant({Model::gjp_lin, BeamKind::cone, Backend::opencl});
    v.name = "gjp_test_knobs_opencl";
    v.argv = gjp_test_knobs_opencl_argv;
    v.metadata = gjp_test_knobs_opencl_metadata;
    v.target = gjp_test_knobs_opencl_metadata()->target;
    expect_agrees_with_the_reference(v);
}
#endif

}  // namespace
