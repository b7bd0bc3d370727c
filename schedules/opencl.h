#pragma once
// OpenCL schedule of the GJP forward projector.
// Measured through PoCL on the 2-core AMD EPYC development VM (no GPU lent
// yet), cylinder, 360 views, median of 3: gjp-lin 22.3 ms per projection on
// S128 (0.079 G ray-samples/s), 191 ms on S256 (0.073 G/s): one work-item per
// ray suits a GPU; PoCL would rather have vectors per work-item (docs/results/speed.md).
#include "../generators/gjp_algorithm.h"
#include "Halide.h"

namespace gjp {

struct OpenClParams {
    int tile_rows;   // work-items along detector rows (the z-coherent axis)
    int tile_cols;   // work-items along detector columns
    int unroll = 1;  // sampling planes per iteration of each work-item's loop
};

inline void schedule_opencl(GjpForwardFuncs &f, const OpenClParams &p) {
    using namespace Halide;
    Var rowo("rowo"), colo("colo"), rowi("rowi"), coli("coli");
    // One work-item per ray; neighbouring work-items take neighbouring rows,
    // which read neighbouring z of the same volume line (coalesced on a GPU).
    // GuardWithIf: detector shapes need not be multiples of the tile.
    f.projection.gpu_tile(f.row, f.col, rowo, colo, rowi, coli, p.tile_rows, p.tile_cols, TailStrategy::GuardWithIf);
    // Each work-item keeps its ray set-up and running sum in registers.
    f.ray.compute_at(f.projection, rowi);
    f.ray_sum.compute_at(f.projection, rowi);
    f.group_range.compute_at(f.projection, rowi);  // a group of one ray
    // Unrolling lets a work-item issue several planes' loads before it waits.
    if (p.unroll > 1) {
        RVar planes("planes"), plane_in("plane_in");
        f.ray_sum.update().split(f.plane.x, planes, plane_in, p.unroll, TailStrategy::GuardWithIf).unroll(plane_in);
    }
}

}  // namespace gjp
