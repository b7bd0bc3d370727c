#pragma once
// CPU schedule of the matched GJP backprojector (the scatter of
// generators/gjp_backward_algorithm.h).
//
// Formulation, by measurement (2-core AMD EPYC VM shared with five other
// builds, load average 11-13; S64 cylinder, 360 views, gjp-lin cone, median
// of 3, ms per projection):
//   atomic scatter into one volume, parallel over angles      28.9
//   4 private partial volumes, border tested per neighbour    25.8
//   4 private partial volumes with a border, no tests         11.0  <- chosen
//   ... and SIMD over sampling planes (race-free, see below)  11.8
// Atomic adds (a compare-and-swap loop per add) cost more than summing the
// partial volumes at the end; vectors of planes do not help because the
// adds stay single-lane gathers and scatters (AVX2 has no scatter).
// A gather (per voxel, the rays whose Eq. 15 neighbourhood holds it) would
// have to invert each ray's sampling; it was not built.
// S256, quiet machine (gjp bench --scene S256 --views 12): 159 ms per
// projection, 0.106 GUPS (voxels x projections / s), against 17 ms for the
// forward column-shared form. Scattering a column's rows plane by plane
// (rows innermost, adjacent z) instead of ray by ray was slower: 418 ms,
// since the plane loop is then no longer trimmed to each ray's range.
// One view (a SART update; gjp bench --scene S256 --views 1, beside a
// two-thread reconstruction, median of 3 x 5 runs): 304 ms before the sum
// left out the empty view share's partial volumes, 282 ms after.
#include "Halide.h"
#include "../generators/gjp_backward_algorithm.h"

namespace gjp {

// Partial volumes of the CPU schedule: one per share of the detector columns.
constexpr int cpu_backward_workers = 4;

struct CpuSimdBackwardParams {
    int vector_width;  // detector rows per SIMD vector in the per-ray set-up
    int workers;       // partial volumes (1: atomic scatter into one volume)
};

inline void schedule_cpu_simd_backward(GjpBackwardFuncs &b, Halide::Func volume,
                                       const CpuSimdBackwardParams &p) {
    using namespace Halide;
    namespace d = ray_sample_dim;
    const RDom &r = b.ray_sample;
    // The zeroed partial volumes and the final sum: dense along z, the
    // fastest axis; one x-slab per task.
    b.partial_backprojection.compute_root()
        .vectorize(b.z, p.vector_width, TailStrategy::GuardWithIf)
        .parallel(b.x);
    Stage scatter = b.partial_backprojection.update();
    if (p.workers > 1) {
        // Each worker scatters its own columns into its own volume: no two
        // tasks write the same voxel, so plain adds suffice.
        Halide::Var worker("worker");
        scatter.fuse(b.column_share, b.view_share, worker).parallel(worker);
    } else {
        // One volume shared by all views: adds must be atomic.
        scatter.atomic().parallel(r[d::angle]);
    }
    // The four Eq. 15 neighbours of a sampling point share its weights.
    scatter.unroll(r[d::neighbour]);
    // A column's ray set-up (and its projection values times |rt|): once,
    // vectorised across its rows, before its samples are scattered.
    b.ray.compute_at(b.partial_backprojection, r[d::col])
        .vectorize(b.row, p.vector_width, TailStrategy::RoundUp);
    // (GuardWithIf: it reads the projections, which end at the detector edge.)
    b.ray_weight.compute_at(b.partial_backprojection, r[d::col])
        .vectorize(b.row, p.vector_width, TailStrategy::GuardWithIf);
    volume.vectorize(b.z, p.vector_width, TailStrategy::GuardWithIf).parallel(b.x);
    b.backprojection.compute_at(volume, b.x).vectorize(b.z, p.vector_width, TailStrategy::GuardWithIf);
    b.backprojection.update().vectorize(b.z, p.vector_width, TailStrategy::GuardWithIf);
}

}  // namespace gjp
