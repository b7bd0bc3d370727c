#pragma once
// OpenCL schedule of the GJP forward projector.
// Measured through PoCL on the 2-core AMD EPYC development VM (no GPU lent
// yet), cylinder, 360 views, median of 3: gjp-lin 22.3 ms per projection on
// S128 (0.079 G ray-samples/s), 191 ms on S256 (0.073 G/s): one work-item per
// ray suits a GPU; PoCL would rather have vectors per work-item (docs/results/speed.md).
#include "../generators/gjp_algorithm.h"
#include "Halide.h"
#include "gjp/column_shared_blocks.h"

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

// The column-shared form (generators/gjp_column_shared.h) for CPU devices
// (PoCL): a work-group per detector column and projection, which makes each
// sampling plane's in-plane interpolated line once, into local memory, with
// vector loads along z; its rows then interpolate along z from it, `lanes`
// rows as one OpenCL vector. PoCL 3.1 on the 2-core AMD EPYC Zen 5 VM
// (AVX-512), 2026-12-25, gjp bench --scene S128 --views 24 --runs 5, two
// runs: 1.48 / 1.59 ms per projection, against the generic form's CPU-device
// twin 8.30 / 6.93, the CPU generic form 1.88 / 2.73 and the CPU pick 0.46 /
// 0.53 (S256, 12 views: 17.1 against 84.3, 22.2 and 4.0). In libraries of
// S128 with other shapes (gjp project --library), one work-item of 16 rows
// per work-group beat two or four (3.6 against 4.7 and 5.8 ms, with the
// program's load), 8 rows per vector 4.7-5.3, scalar rows (32 or 64
// work-items) 12-14. The row loop stays a gather
// per row from local memory (Halide's OpenCL C has no dynamic permute).
//
// Halide 14 packs a kernel's local allocations into one buffer and indexes a
// vector access as (offset + index) / lanes: every allocation spans whole
// vectors (rows aligned to the lanes, the line and the in-plane pairs bounded
// to whole vectors), or the vector accesses land between vectors. The ray
// set-up stays per lane (vectorised, its Tuple needs shuffles the OpenCL C
// generator lacks), as does the output stage (a vector store there would be
// guarded per lane, which it cannot print).
inline void schedule_opencl_column_shared(GjpForwardFuncs &f, const OpenClParams &p) {
    using namespace Halide;
    const int items = p.tile_rows, lanes = p.rays_per_work_item;
    _halide_user_assert(lanes <= column_shared_z_tile)
        << "rays_per_work_item " << lanes << ": the line's whole vectors would start below the zero slices";
    Var rowo("rowo"), item("item"), lane("lane"), zo("zo"), zi("zi"), io("io"), ii("ii");
    // A stage's loop over rows, z or planes: `lanes` adjacent values per
    // work-item, `items` work-items, serial beyond; the lanes rounded up
    // where the stage's buffer may grow, the work-items guarded (a scalar test).
    auto across_items = [&](Stage s, const VarOrRVar &v, const VarOrRVar &outer, const VarOrRVar &inner,
                            TailStrategy lane_tail) {
        s.split(v, v, lane, lanes, lane_tail)
            .split(v, outer, inner, items, TailStrategy::GuardWithIf)
            .gpu_threads(inner);
    };
    auto whole_vectors = [&](const Expr &e) { return (e + (lanes - 1)) / lanes * lanes; };

    f.projection.reorder(f.row, f.col, f.angle).gpu_blocks(f.col, f.angle);
    across_items(f.projection, f.row, rowo, item, TailStrategy::GuardWithIf);
    // The column's rays and running sums, in local memory for the whole walk.
    f.ray.compute_at(f.projection, f.col).align_bounds(f.row, lanes);
    across_items(f.ray, f.row, rowo, item, TailStrategy::RoundUp);
    f.ray_sum.compute_at(f.projection, f.col).align_bounds(f.row, lanes);
    across_items(f.ray_sum, f.row, rowo, item, TailStrategy::RoundUp);
    f.ray_sum.vectorize(lane);
    // Sampling planes outermost: each plane's line is made once per column.
    across_items(f.ray_sum.update(), f.row, rowo, item, TailStrategy::RoundUp);
    f.ray_sum.update().reorder(rowo, f.plane.x).vectorize(lane);
    // Local memory is sized at launch, from the volume's shape: the in-plane
    // pairs of every plane, and the line over the whole bordered z range
    // (its whole vectors start below z = -1, in the zero slices the runtime
    // adds there, column_shared_blocks.h).
    f.in_plane.bound(f.i_plane, 0, whole_vectors(largest_extent(f.volume_shape))).compute_at(f.projection, f.col);
    across_items(f.in_plane, f.i_plane, io, ii, TailStrategy::GuardWithIf);
    Expr line_extent = whole_vectors(f.volume_shape[2] + 2);
    f.line.bound(f.z, f.volume_shape[2] + 1 - line_extent, line_extent)
        .store_at(f.projection, f.col)
        .compute_at(f.ray_sum, f.plane.x);
    across_items(f.line, f.z, zo, zi, TailStrategy::GuardWithIf);
    f.line.vectorize(lane);
}

}  // namespace gjp
