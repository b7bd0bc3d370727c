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
// One view (a SART update; gjp bench --scene S256 --views 1, median of 3
// bench runs of 5): leaving the empty view share's partial volumes out of
// the sum gave 304 -> 282 ms beside a two-thread reconstruction, and
// 204 -> 195 ms (within noise) on the quiet machine.
// Tried 2026-12-23, 2-core AMD EPYC Zen 3 VM (AVX2), the RTK-style tilted
// scan at N = 128 (128 x 128 detector), gjp bench --runs 5, alternating with
// this form; none was kept:
// - rows in groups of 8 walking the union of their planes together, so that
//   each plane's adds land on a few volume lines: 34.5-35.0 ms per
//   projection (36 views) against 11.1-12.6 here; with each plane's
//   neighbour voxels and weights first computed in vectors across the group
//   (the scalar loop then only loads and adds) 18.2-19.8, and with rows 4
//   apart in turn (no load of a voxel just stored) 18.2-18.5. perf put the
//   time of all three on the volume loads, as it does here (30% on the
//   first read-add-write of a sample): the scatter waits on memory, not on
//   its arithmetic;
// - no partial volumes: one bordered volume shared out by z, 8 slabs at
//   once, each ray walking only the planes that can reach a slab, and a
//   neighbour outside the slab adding 0 at the slab's edge (medians of
//   three alternating rounds, ms per projection, against this form):
//   gjp-lin one view 24.7 against 21.3, 36 views 21.3 against 19.9; gjp-spl
//   26.6-29.3 against 14.1-20.2 and pencil 35.0-37.2 against 21.1-24.3 (36
//   views). The zeroing and summing it saves cost less than each share's
//   ray set-up and the per-neighbour clamp and select; with the ray set-up
//   once per view for all slabs it was slower still (28.4-29.4 against
//   17.9-18.0, 36 views), and with a branch per neighbour instead of the
//   select LLVM no longer shares a sample's arithmetic between its four
//   neighbours (2x slower).
#include "../generators/gjp_backward_algorithm.h"
#include "../generators/gjp_backward_column_shared.h"
#include "Halide.h"
#include "cpu_simd.h"
#include "gjp/backward_partials.h"
#include "task_scratch.h"

namespace gjp {

struct CpuSimdBackwardParams {
    int vector_width;  // detector rows per SIMD vector in the per-ray set-up
    int workers;       // partial volumes (1: atomic scatter into one volume)
};

// Both forms: the partial volumes zeroed, and their sum, dense along z,
// the fastest axis; one x-slab per task.
inline void schedule_partial_volume_sum(GjpBackwardFuncs &b, Halide::Func volume, const CpuSimdBackwardParams &p) {
    using namespace Halide;
    b.partial_backprojection.compute_root().vectorize(b.z, p.vector_width, TailStrategy::GuardWithIf).parallel(b.x);
    volume.vectorize(b.z, p.vector_width, TailStrategy::GuardWithIf).parallel(b.x);
    b.backprojection.compute_at(volume, b.x).vectorize(b.z, p.vector_width, TailStrategy::GuardWithIf);
    b.backprojection.update().vectorize(b.z, p.vector_width, TailStrategy::GuardWithIf);
}

inline void schedule_cpu_simd_backward(GjpBackwardFuncs &b, Halide::Func volume, const CpuSimdBackwardParams &p) {
    using namespace Halide;
    namespace d = ray_sample_dim;
    const RDom &r = b.ray_sample;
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
    b.ray.compute_at(b.partial_backprojection, r[d::col]).vectorize(b.row, p.vector_width, TailStrategy::RoundUp);
    // (GuardWithIf: it reads the projections, which end at the detector edge.)
    b.ray_weight.compute_at(b.partial_backprojection, r[d::col])
        .vectorize(b.row, p.vector_width, TailStrategy::GuardWithIf);
    keep_on_the_task_stack({b.ray, b.ray_weight});
    schedule_partial_volume_sum(b, volume, p);
}

// The column-shared form (gjp_backward_column_shared.h). S256, Intel Xeon
// VM (AVX-512), quiet, gjp bench median of 3 runs of 5, against the scatter
// above in the same runs, when it still scattered into two partial volumes
// per view share: gjp-lin 36.6 ms per projection (0.46 GUPS) over 12 views
// against 153.7, and 81.8 against 195 ms for a single view (a SART update;
// one view alone paid for zeroing and summing two 69 MB partial volumes);
// gjp-spl 42.1 against 141.8 ms (12 views). Now one volume, blocks of
// columns in parallel; 2-core Intel Xeon VM @ 2.0 GHz (model 85, AVX-512),
// gjp-lin, gjp bench --runs 5, medians, the two-partial-volume build and
// this one alternating: S128 one view 12.6 -> 7.5 ms, 12 views 9.4 -> 7.4;
// S256 one view 109 -> 72 ms, 12 views 81 -> 67 (forward: 29-30 ms).
// Tried on that VM, 2026-12-18, gjp bench --scene S256 --views 12 --runs 5,
// AVX-512, against 61-68 ms (min-median) before each; perf put 70% in the
// rows' scalar scatter into the z line and 25% in malloc/free of the
// per-plane line and z pairs; none was kept:
// - the line and z pairs stored per column (store_at): 80-100 ms (sliding
//   window recomputation, no storage folding);
// - the same on the stack (store_in(Stack)): malloc gone from the profile,
//   62-67 ms (the allocator's fast path had cost little);
// - the rows into 4 lines by row mod 4, summed into the volume (to break the
//   read-modify-write chain between consecutive rows): 103-116 ms (spills);
// - the rows in two halves taken in turn in one loop body: 64-66 ms.
// Tried 2026-12-21, 2-core AMD EPYC Zen 4 VM (avx512), S128 about y, 360
// views, one SART iteration (gjp reconstruct, five alternating runs): a twin
// of this form that also writes SART's column sums B 1 in the same call (a
// second z line of the rows' |rt|, both lines added with the same in-plane
// weights; a Tuple output) took 2.40-3.04 s (median 2.66) for backprojection
// and sums, against 2.41-2.84 s (median 2.52) for this form called twice, on
// the residual and on ones: the rows' scalar scatter, doubled either way,
// dominates, and the shared ray set-up saved nothing measurable. Not kept.
// (Halide 14 also fails, StorageFlattening, on one Tuple of z pairs
// realised in the plane loop for two lines.)
// 2026-12-23, 2-core AMD EPYC Zen 3 VM (AVX2, no AVX-512), gjp bench, this
// AVX2 variant against the build before, alternating, medians of the runs'
// medians: the z pairs now carry the rows' values times their weights and
// the clamp into the border (vectorised), the scatter only loads and adds
// (10 instructions a row where it had 16), and the z pairs and line live on
// the stack (malloc and free had taken 13% of the samples here). S128, 36
// views (5 rounds): 3.99 -> 3.12 ms per projection (forward gather form in
// the same runs 2.0-2.4); S256, 12 views (3 rounds): 44.8 -> 26.9 ms
// (forward 16.8-16.9). Scattering all rows' floor neighbours first and then
// all ceilings (no store-to-load chain between consecutive rows) measured
// the same as rows outer, within the VM's noise. Then the ceiling taken as
// fl + 1 (adding 0 there where cl = fl), one index per row instead of two,
// four alternating rounds: S128 3.15 -> 2.73 ms (AVX2), S256 25.3 -> 22.8.
// 2026-12-24, 2-core AMD EPYC Zen 5 VM (family 26 model 2), gjp bench
// --scene S256 --views 12 --runs 3, against 11.2 ms (AVX2) and 10.6
// (AVX-512) per projection (the forward gather form 2.6 ms there), neither
// kept: the even rows first, then the odd ones (rows two apart touch other
// z): 13.0 and 11.9 ms; the volume lines of the plane 4 ahead prefetched as
// the forward form does (schedules/plane_prefetch.h): 11.8 and 10.1 ms, and
// SSE4.1 14.2 -> 17.3. Kept: on AVX-512 the rows' scatter sixteen rows at a
// time (the generator's lowering pass, schedules/line_scatter.h): 10.7-11.1
// -> 9.8-10.0 ms, S128 1.28 -> 1.09.
// Later that day (VM slower; docs/results/backprojection.md): plane_chunks,
// two passes over the volume in chunks of 8 sampling planes with every view
// added into a chunk while it is in cache, each column's rows' z from its
// first and last rows (a third of the per-chunk table): gjp bench --scene
// S256 --views 12, 10.57 against 13.03 ms (AVX2 13.97 against 16.80), but one
// view 17.7 against 14.4 and S128 1.73 against 1.47: the registry takes it past
// 32 MiB of volume for calls of several views. Not kept: the rows' windows
// extended to rows closer than a voxel (no change within noise; the volume
// lines' read-modify-write, about 40% of the time, hides the scatter); the
// lines into the volume in vectors of 64 along z (2026-12-25, same VM, AVX-512,
// S256 12 views, three alternating rounds: views outer 13.2-14.6 against
// 12.5-13.5 ms, chunks 9.9-11.9 against 10.2-13.8), meant to check the
// scatter's predicate, which LLVM re-tests per vector (the volume's stores
// may alias the rays' tables), once per 64 voxels instead of 16.
// Kept instead (2026-12-25, same VM, AVX-512, five alternating rounds): the
// predicate hoisted out of the z loops by the generator's lowering pass
// (schedules/invariant_conditions.h): S256 12 views, chunks 11.99 -> 9.24 ms
// (AVX2 15.73 -> 13.25, SSE4.1 24.28 -> 17.85), views outer 13.65 -> 12.33;
// one view unchanged within noise.
inline void schedule_cpu_simd_backward_column_shared(GjpBackwardFuncs &b, const CpuSimdBackwardParams &p,
                                                     bool plane_chunks) {
    using namespace Halide;
    const RDom &r = b.ray_sample;
    Func volume = b.backprojection;
    // Zeroing the volume: dense along z, one x-slab per task.
    volume.vectorize(b.z, p.vector_width, TailStrategy::GuardWithIf).parallel(b.x);
    Stage lines_into_volume = volume.update();
    RVar column, plane, neighbour;
    if (plane_chunks) {
        // The chunks of one pass at once: they hold disjoint voxels, which
        // Halide cannot prove.
        namespace d = chunked_ray_sample_dim;
        column = r[d::col], plane = r[d::plane_in_chunk], neighbour = r[d::in_plane_neighbour];
        lines_into_volume.allow_race_conditions()
            .reorder(b.z, neighbour, plane, column, r[d::angle], r[d::chunk], r[d::axis])
            .parallel(r[d::chunk]);
    } else {
        // The blocks of one parity at once: they touch disjoint voxel lines
        // (the runtime admits only scenes where they do), which Halide cannot
        // prove.
        namespace d = column_ray_sample_dim;
        column = r[d::col_in_block], plane = r[d::plane], neighbour = r[d::in_plane_neighbour];
        lines_into_volume.allow_race_conditions()
            .reorder(b.z, neighbour, plane, column, r[d::block_pair], r[d::parity], r[d::angle])
            .parallel(r[d::block_pair]);
    }
    // A line goes into the volume as dense vectors along z.
    lines_into_volume.vectorize(b.z, p.vector_width, TailStrategy::GuardWithIf).unroll(neighbour);
    if (plane_chunks) {
        // Once per call, as each column comes back once per chunk: its pass,
        // its in-plane ray (row 0), its first and last rows' z, and its rows'
        // values, rows fastest (one dense read per chunk). The rows' values
        // and z set up their rays inline, from a copy of the ray taken before
        // the ray itself (row 0 only) goes to the root.
        b.ray.clone_in({b.ray_weight, b.column_z});
        b.ray.compute_root();
        b.column_pass.compute_root();
        b.column_z.compute_root();
        b.ray_weight.compute_root()
            .reorder_storage(b.row, b.col, b.angle)
            .vectorize(b.row, p.vector_width, TailStrategy::GuardWithIf)
            .parallel(b.angle);
        b.in_plane.compute_at(volume, column)
            .vectorize(b.i_plane, p.vector_width, TailStrategy::RoundUp)
            .store_in(MemoryType::Stack);
    } else {
        // Per column: the rays' set-up and values, vectorised across the rows.
        b.ray.compute_at(volume, column).vectorize(b.row, p.vector_width, TailStrategy::RoundUp);
        b.ray_weight.compute_at(volume, column).vectorize(b.row, p.vector_width, TailStrategy::GuardWithIf);
        b.in_plane.compute_at(volume, column).vectorize(b.i_plane, p.vector_width, TailStrategy::RoundUp);
        keep_on_the_task_stack({b.ray, b.ray_weight, b.in_plane});
    }
    // Per sampling plane: the rows' z pairs (vectorised), then their scalar
    // scatter into a z line that stays in L1, zeroed anew for each plane.
    b.z_pair.compute_at(b.line_backprojection, b.i_plane)
        .vectorize(b.row, p.vector_width, TailStrategy::RoundUp)
        .store_in(MemoryType::Stack);
    b.line_backprojection.compute_at(volume, plane)
        .vectorize(b.z, p.vector_width, TailStrategy::GuardWithIf)
        .store_in(MemoryType::Stack);
    b.line_backprojection.update().unroll(b.row_sample.x);
}

}  // namespace gjp
