#pragma once
// The one place a CPU schedule's SIMD width comes from.
#include "Halide.h"

namespace gjp {

// Floats per SIMD vector (detector rows, or voxels along z): `asked`, or (0)
// the target's natural width for float32, 4 on SSE4.1, 8 on AVX2 and 16 on
// AVX-512, so one schedule fits every instruction set.
inline int floats_per_vector(const Halide::Target &target, int asked) {
    return asked > 0 ? asked : target.natural_vector_size<float>();
}

}  // namespace gjp
