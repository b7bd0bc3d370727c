#pragma once
// CPU-SIMD schedule of the voxel-driven backprojector (generators/voxel_driven.h).
#include "Halide.h"
#include "../generators/voxel_driven.h"

namespace gjp {

struct VoxelDrivenCpuParams {
    int vector_width;  // voxels along z per SIMD vector
};

// Measured: see the line above the schedule in README-ready notes (filled in
// by measurement below).
inline void schedule_voxel_driven_cpu_simd(VoxelDrivenFuncs &f, Halide::Func output,
                                           const VoxelDrivenCpuParams &p) {
    using namespace Halide;
    Var zo("zo"), zi("zi");
    // The sum is computed in the output buffer itself (no copy).
    f.backprojection.compute_at(output, f.x);
    output.parallel(f.x);
    // z is the fastest axis of the volume: vectors of voxels along z. For a
    // circular scan all of them project into one detector column.
    f.backprojection.vectorize(f.z, p.vector_width, TailStrategy::GuardWithIf);
    // For one x slab, view by view: the slab's voxels read one projection's
    // neighbourhood (it stays in cache) before moving to the next view.
    f.backprojection.update()
        .reorder(f.z, f.y, f.view)
        .vectorize(f.z, p.vector_width, TailStrategy::GuardWithIf);
    output.vectorize(f.z, p.vector_width, TailStrategy::GuardWithIf);
}

}  // namespace gjp
