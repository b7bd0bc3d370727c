#pragma once
// How the pipeline's volume input is stored. The algorithm always reads
// volume(z, y, x); a layout is only the order of the stored dimensions, so
// that a schedule can be measured against another memory order without a
// second copy of the algorithm (docs/conventions.md: "measure other layouts before
// adopting them").
#include "Halide.h"
#include "gjp/variant_kinds.h"

namespace gjp {

// The stored input seen as volume(z, y, x). The z-fastest input is returned as
// it is (no wrapper stage); the x-fastest one through an inlined wrapper.
inline Halide::Func volume_as_zyx(const Halide::Func &stored, VolumeLayout layout) {
    if (layout == VolumeLayout::z_fastest) return stored;
    Halide::Var z("z"), y("y"), x("x");
    Halide::Func zyx("volume_zyx");
    zyx(z, y, x) = stored(x, y, z);
    return zyx;
}

// Stored dimension of the volume's axis k (0: x, 1: y, 2: z).
inline int stored_dim(VolumeLayout layout, int k) {
    return layout == VolumeLayout::z_fastest ? 2 - k : k;
}

}  // namespace gjp
