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
    // Adjacent detector rows per work-item, as one OpenCL vector (1: one ray
    // per work-item, the GPU shape). The generator clips each work-item's
    // rows together (ray_group), so its lanes walk one sampling loop.
    int rays_per_work_item = 1;
};

// Unrolling lets a work-item issue several planes' loads before it waits.
inline void unroll_sampling_loop(GjpForwardFuncs &f, int unroll) {
    using namespace Halide;
    if (unroll <= 1) return;
    RVar planes("planes"), plane_in("plane_in");
    f.ray_sum.update().split(f.plane.x, planes, plane_in, unroll, TailStrategy::GuardWithIf).unroll(plane_in);
}

// A vector of rays per work-item: what a CPU device wants (the built-in
// ..._opencl_cpu_device variants; the registry takes them on a CPU device). PoCL 3.1 on the
// 2-core AMD EPYC Zen 5 VM (AVX-512), S128, 36 views, gjp-lin generic form
// (gjp compile's library, gjp project --library --no-check), four
// alternating rounds, ms per projection: one ray per work-item 14.8-15.7
// (28.1 in the first, PoCL compiling), 8 rays 12.7-13.2, 16 rays 10.6-11.1;
// the same schedule built by Halide 21 from PyPI 11.1-12.3. gjp tune --scene
// S128 --target opencl --only rays, 24 views, interleaved: 16 rays in
// work-groups of 16 x 1 at 0.43-0.44x the default's time. The output stage
// stays a scalar loop over the work-item's rows: vectorised, both Halide
// 14's and 21's OpenCL C generators stop ("Unsupported vector width in
// OpenCL C", "Unhandled intrinsic in C backend: extract_mask_element").
inline void schedule_opencl_ray_vectors(GjpForwardFuncs &f, const OpenClParams &p) {
    using namespace Halide;
    const int lanes = p.rays_per_work_item;
    Var rowo("rowo"), rays("rays"), block_row("block_row"), block_col("block_col"), item_row("item_row"),
        item_col("item_col");
    f.projection.split(f.row, rowo, rays, lanes, TailStrategy::GuardWithIf)
        .split(rowo, block_row, item_row, p.tile_rows, TailStrategy::GuardWithIf)
        .split(f.col, block_col, item_col, p.tile_cols, TailStrategy::GuardWithIf)
        .reorder(rays, item_row, item_col, block_row, block_col, f.angle)
        .gpu_blocks(block_row, block_col)
        .gpu_threads(item_row, item_col);
    // The work-item's rays, their group's sampling range and running sums:
    // once per work-item, the rays as vector lanes.
    f.ray.compute_at(f.projection, item_row).align_bounds(f.row, lanes).vectorize(f.row, lanes, TailStrategy::RoundUp);
    f.group_range.compute_at(f.projection, item_row);
    f.ray_sum.compute_at(f.projection, item_row)
        .align_bounds(f.row, lanes)
        .vectorize(f.row, lanes, TailStrategy::RoundUp);
    f.ray_sum.update().vectorize(f.row, lanes, TailStrategy::RoundUp);
    unroll_sampling_loop(f, p.unroll);
}

inline void schedule_opencl(GjpForwardFuncs &f, const OpenClParams &p) {
    using namespace Halide;
    if (p.rays_per_work_item > 1) {
        schedule_opencl_ray_vectors(f, p);
        return;
    }
    Var rowo("rowo"), colo("colo"), rowi("rowi"), coli("coli");
    // One work-item per ray; neighbouring work-items take neighbouring rows,
    // which read neighbouring z of the same volume line (coalesced on a GPU).
    // GuardWithIf: detector shapes need not be multiples of the tile.
    f.projection.gpu_tile(f.row, f.col, rowo, colo, rowi, coli, p.tile_rows, p.tile_cols, TailStrategy::GuardWithIf);
    // Each work-item keeps its ray set-up and running sum in registers.
    f.ray.compute_at(f.projection, rowi);
    f.ray_sum.compute_at(f.projection, rowi);
    f.group_range.compute_at(f.projection, rowi);  // a group of one ray
    unroll_sampling_loop(f, p.unroll);
}

}  // namespace gjp
