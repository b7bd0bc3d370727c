#pragma once
// OpenCL schedule of the voxel-driven backprojector (generators/voxel_driven.h).
#include "Halide.h"
#include "../generators/voxel_driven.h"

namespace gjp {

struct VoxelDrivenOpenClParams {
    int tile_z;  // work-items along z (the fastest axis of the volume)
    int tile_y;
};

inline void schedule_voxel_driven_opencl(VoxelDrivenFuncs &f, Halide::Func output,
                                         const VoxelDrivenOpenClParams &p) {
    using namespace Halide;
    Var zo("zo"), yo("yo"), zi("zi"), yi("yi");
    // One work-item per voxel, its sum over the views in a register;
    // neighbouring work-items take neighbouring z, which read neighbouring
    // detector rows of one column (coalesced on a GPU).
    // (Computing the sum at the output's threads, compute_at(output, zi),
    // gave an all-zero volume on PoCL 3.1: the sum runs in its own kernels.)
    f.backprojection.compute_root().gpu_tile(f.z, f.y, zo, yo, zi, yi, p.tile_z, p.tile_y,
                                             TailStrategy::GuardWithIf);
    f.backprojection.update().gpu_tile(f.z, f.y, zo, yo, zi, yi, p.tile_z, p.tile_y,
                                       TailStrategy::GuardWithIf);
    output.gpu_tile(f.z, f.y, zo, yo, zi, yi, p.tile_z, p.tile_y, TailStrategy::GuardWithIf);
}

}  // namespace gjp
