#pragma once
// OpenCL schedule of the voxel-driven backprojector (generators/voxel_driven.h).
#include "../generators/voxel_driven.h"
#include "Halide.h"

namespace gjp {

struct VoxelDrivenOpenClParams {
    int tile_z;  // work-items along z (the fastest axis of the volume)
    int tile_y;
};

// Through PoCL on the 2-core development VM (no GPU lent), under a load
// average of ~16 from other jobs: 3.65 s for 64^3 voxels x 36 views
// (0.003 G voxel updates/s); agrees with the CPU-SIMD variant to 4.5e-7
// relative. Computing the sum in its own kernels (compute_root + gpu_tile
// of the update) measured 3.25 s, the same within the noise; this form
// keeps each voxel's sum in a register, as a GPU wants.
inline void schedule_voxel_driven_opencl(VoxelDrivenFuncs &f, Halide::Func output, const VoxelDrivenOpenClParams &p) {
    using namespace Halide;
    Var zo("zo"), yo("yo"), zi("zi"), yi("yi");
    // One work-item per voxel, its sum over the views in a register;
    // neighbouring work-items take neighbouring z, which read neighbouring
    // detector rows of one column (coalesced on a GPU).
    output.gpu_tile(f.z, f.y, zo, yo, zi, yi, p.tile_z, p.tile_y, TailStrategy::GuardWithIf);
    f.backprojection.compute_at(output, zi);
}

}  // namespace gjp
