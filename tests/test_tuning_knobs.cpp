// The tuning knobs of the generator (gjp tune's sweep) change how a pipeline
// runs, never what it computes: the volume layouts at the boundary, and a
// variant with every knob away from its default (x-fastest volume, unrolled
// sampling loop with a tail, columns in parallel, 8-row vectors, ray groups
// of 16, the neighbours read by AVX2 gather instructions), built for this
// test only, against the double-precision reference.
#include <gtest/gtest.h>

#include <HalideRuntime.h>

#include "algorithm1.h"
#include "gjp/cross_validation.h"
#include "gjp/forward.h"
#include "gjp/phantom.h"
#include "gjp/volume_layout.h"
#include "gjp_test_knobs.h"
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

TEST(TuningKnobs, VariantWithEveryKnobMovedAgreesWithTheReference) {
    Variant v = find_variant({Model::gjp_lin, BeamKind::cone});
    v.name = "gjp_test_knobs";
    v.argv = gjp_test_knobs_argv;
    v.metadata = gjp_test_knobs_metadata;
    v.target = gjp_test_knobs_metadata()->target;
    // An anisotropic box and detector (test::small_scene) with views of every
    // driving axis, and the S64 phantom on views away from multiples of 45 degrees.
    const Scene small = test::small_scene(BeamKind::cone);
    const Scene s64 = test::subset_of_named("S64", {5, 50, 95, 140, 187, 230, 275, 322});
    for (const Scene *scene : {&small, &s64}) {
        const Volume volume =
            scene == &small ? test::random_volume(scene->volume.shape, 99u) : shepp_logan(scene->volume);
        const Projections ref = reference_forward(volume, *scene, Model::gjp_lin);
        const Projections out = forward(volume, *scene, v);
        const Agreement a = compare(ref, out, 1e-5);
        EXPECT_TRUE(a.pass) << scene->name << ": " << a.summary();
        EXPECT_LE(test::rel_l2(ref, out), 1e-5) << scene->name;
    }
}

}  // namespace
