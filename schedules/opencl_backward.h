#pragma once
// OpenCL schedule of the matched GJP backprojector: one work-item per ray,
// scattering with atomic adds (float adds: an atomic_cmpxchg loop, see the
// generated .stmt). On a GPU the atomic scatter is the usual choice (many
// work-items, fast atomics); private volumes per work-group would not fit.
// Measured through PoCL on the 2-core development VM (no GPU lent), load
// average 14-17 from other builds, cylinder, gjp-lin cone, median of 3:
// 44 ms per projection on S64 (360 views; an earlier build that tested the
// border per neighbour), 2187 ms on S256 (12 of the 360 views), 0.008 GUPS.
#include "../generators/gjp_backward_algorithm.h"
#include "Halide.h"

namespace gjp {

struct OpenClBackwardParams {
    int tile_rows;  // work-items along detector rows (the z-coherent axis)
    int tile_cols;  // work-items along detector columns (volume tiles: rows)
};

inline void schedule_opencl_backward(GjpBackwardFuncs &b, Halide::Func volume, const OpenClBackwardParams &p) {
    using namespace Halide;
    namespace d = ray_sample_dim;
    const RDom &r = b.ray_sample;
    Var zo("zo"), yo("yo"), zi("zi"), yi("yi");
    // Zeroing and summing: one work-item per voxel, z across neighbouring
    // work-items (coalesced).
    b.partial_backprojection.compute_root().gpu_tile(b.z, b.y, zo, yo, zi, yi, p.tile_rows, p.tile_cols,
                                                     TailStrategy::GuardWithIf);
    volume.gpu_tile(b.z, b.y, zo, yo, zi, yi, p.tile_rows, p.tile_cols, TailStrategy::GuardWithIf);
    // One work-item per ray: neighbouring rows scatter to neighbouring z of
    // the same volume line. Rays of one view may hit the same voxel, and all
    // views share the volume, so adds are atomic.
    RVar rowo("rowo"), rowi("rowi"), colo("colo"), coli("coli");
    b.partial_backprojection.update()
        .atomic()
        .split(r[d::row], rowo, rowi, p.tile_rows, TailStrategy::GuardWithIf)
        .split(r[d::col], colo, coli, p.tile_cols, TailStrategy::GuardWithIf)
        .reorder(r[d::neighbour], r[d::plane], rowi, coli, rowo, colo, r[d::angle])
        .gpu_threads(rowi, coli)
        .gpu_blocks(rowo, colo)
        .unroll(r[d::neighbour]);
    // Each work-item keeps its ray set-up in registers.
    b.ray.compute_at(b.partial_backprojection, rowi);
    b.ray_weight.compute_at(b.partial_backprojection, rowi);
}

}  // namespace gjp
