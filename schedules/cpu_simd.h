#pragma once
// CPU-SIMD schedules of the GJP forward projector, one per form, for every
// instruction set: widths come from the target (floats_per_vector), the tuned
// knobs per ISA from schedules/tuned.json. Each schedule opens with its
// figures, with the machine and the target they were measured on (all of
// them: docs/results/speed.md). AVX2 = x86-64-linux-avx-avx2-f16c-fma-sse41, AVX-512 =
// x86-64-linux-avx-avx2-avx512-avx512_skylake-f16c-fma-sse41.
#include "../generators/gjp_algorithm.h"
#include "Halide.h"
#include "gjp/column_shared_blocks.h"
#include "task_scratch.h"
#include "vector_width.h"

namespace gjp {

// What runs in parallel on the cores.
enum class ParallelSplit {
    projections,  // one projection per core at a time (many projections)
    columns,      // the columns of one projection across the cores (few projections)
};

// How the generic form's vectors of rows walk the sampling planes.
enum class RowWalk {
    each_vector,   // one vector of rows through all its planes, then the next
    whole_column,  // all vectors of a column one plane at a time: the plane's
                   // volume lines are read once per column, then from L1
};

struct CpuSimdParams {
    int vector_width;  // detector rows per SIMD vector
    int unroll = 1;    // sampling planes per iteration of the sampling loop
    ParallelSplit parallel = ParallelSplit::projections;
    RowWalk walk = RowWalk::each_vector;
};

// Generic form. gjp-lin on S256: 30.1 ms per projection on a 2-core AMD EPYC
// (Zen 3) VM, AVX2, 8 rows per vector (gjp tune, 24 views, median of 5: 16 or
// 32 rows and unrolling by 2 or 4 within noise or slower), where the plain
// C++ loop takes 29.7 ms and RTK 59.7; 46.2 ms on the 2-core Intel Xeon VM,
// AVX-512 (tuned there: 32 rows, unroll 4). On a slower 2-core Intel Xeon
// VM @ 2.0 GHz (family 6 model 85, AVX-512), 2026-12-18, gjp bench --views 36,
// one run: 83.4 ms on AVX-512, 84.1 on AVX2, against the plain loop's 142.4
// and RTK's 195.3. Four computed-index loads per sample bound it (Halide 14
// emits scalar loads and inserts, no gather instruction, on either ISA). On
// a 2-core AMD EPYC Zen 5 VM (family 26 model 2), 2026-12-24, gjp bench
// --views 36, one run: S256 19.28 ms on AVX2, 14.53 on AVX-512 (16 rows, no
// unrolling: the Intel VM's 32 rows unrolled by 4 took 1.5x as long there);
// RTK's tilted scan 21.89 / 17.73 against RTK's 41.06. The loads as
// vgatherdps (gathers=true, schedules/gather_instructions.h) were slower
// there on both ISAs. Where z never drives (driving_axes=xy, the built-in
// *_cpu_xy variants), each z pair is one 64-bit load per lane
// (gjp_voxel_pair): RTK's tilted scan, same VM, 2026-12-24, gjp bench
// --views 36, one run: 14.83 ms on AVX-512 and 18.25 on AVX2, against 23.66
// / 28.33 for the every-scene variants and RTK's 46.63. Tried there and no
// faster (docs/results/speed.md): the pairs from dense windows of the 2-3
// volume lines a vector meets per plane, and their lines prefetched 2-12
// planes ahead.
inline void schedule_cpu_simd(GjpForwardFuncs &f, const CpuSimdParams &p) {
    using namespace Halide;
    Var rowo("rowo"), rowi("rowi");
    // Adjacent detector rows step along z, the fastest axis of the volume, so
    // a vector of rows reads a short window of one volume line: the paper's
    // coherent access. Projections are independent: one per core at a time.
    f.projection.split(f.row, rowo, rowi, p.vector_width, TailStrategy::GuardWithIf)
        .vectorize(rowi)
        .reorder(rowi, rowo, f.col, f.angle)
        .parallel(p.parallel == ParallelSplit::projections ? f.angle : f.col);
    // The per-ray set-up is cheap and used by every sample: once per vector
    // of rays, kept in registers.
    // (Split by the vector width again so a partial last vector still
    // vectorises: these Funcs are internal, so computing a few rows past the
    // detector edge is harmless.)
    // (whole_column: the set-up and the sums of all the column's rays at
    // once, so that its vectors can take the planes in step.)
    const bool whole_column = p.walk == RowWalk::whole_column;
    const Var &sums_at = whole_column ? f.col : rowo;
    f.ray.compute_at(f.projection, sums_at)
        .align_bounds(f.row, p.vector_width)
        .vectorize(f.row, p.vector_width, TailStrategy::RoundUp);
    // All lanes walk the sampling planes together (the sampling loop outside
    // the lanes), so each vector of rays visits each plane once.
    // The group's sampling range is one scalar loop bound per vector; aligning
    // the vectors to the groups lets Halide see that (row / group is uniform
    // across the lanes) and trim the sampling loop to it.
    f.group_range.compute_at(f.projection, sums_at);
    f.ray_sum.compute_at(f.projection, sums_at)
        .align_bounds(f.row, p.vector_width)
        .vectorize(f.row, p.vector_width, TailStrategy::RoundUp);
    keep_on_the_task_stack({f.ray, f.group_range, f.ray_sum});
    Var lanes("lanes"), vectors("vectors");
    Stage sampling = f.ray_sum.update();
    sampling.split(f.row, vectors, lanes, p.vector_width, TailStrategy::RoundUp).vectorize(lanes);
    if (whole_column) sampling.reorder(lanes, vectors, f.plane.x);
    else sampling.reorder(lanes, f.plane.x, vectors);
    // Unrolling gives the out-of-order core independent neighbour loads of
    // several planes (the loads, not the arithmetic, bound this loop).
    if (p.unroll > 1) {
        RVar planes("planes"), plane_in("plane_in");
        sampling.split(f.plane.x, planes, plane_in, p.unroll, TailStrategy::GuardWithIf).unroll(plane_in);
    }
}

}  // namespace gjp

namespace gjp {

// Both column-shared schedules: a column at a time, since its rows share the
// in-plane work; the cores take blocks of a view's columns, so that a single
// view (a SART update) keeps them all busy (one view per core left the second
// core idle there); the column's ray set-up vectorised across its rows.
// gjp-lin S256, quiet, gjp bench median of 3 runs of 5, against one view per
// task in the same runs: 14.7 against 24.9 ms for a single view, 10.5
// against 11.0 ms per projection over 12 views. (Single columns as tasks
// were slower over 12 views, presumably as the cores then alternate between
// neighbouring columns, which share their volume lines.)
// The order of the tasks follows the volume's size. Where the volume stays
// in the last-level cache (S128: 8 MiB), the tasks take all of a view's
// column blocks before the next view's, so that each core keeps to its own
// part of the volume. Past it, a block of columns goes through all the views
// in turn: successive views of a circular scan read nearly the same volume
// lines, which then come from the cache rather than from memory. 2-core AMD
// EPYC Zen 5 VM (family 26 model 2, 32 MiB L3), gjp-lin column-shared
// gather, gjp bench --scaling, 2026-12-25, three alternating runs, ms per
// projection, views within a block against blocks within a view:
//   S256, 360 views, AVX-512:  2.80-3.05 against 4.55-4.72
//        (the hand-written kernel, reordered alike: 2.25-2.53 against 2.92-3.15)
//   S256,  36 views, AVX-512:  3.26-4.02 against 4.77-5.04; AVX2 5.12-5.35 against 5.29-5.74
//   S128,  36 views, AVX-512:  0.57-0.69 against 0.37-0.52 (hence the condition)
constexpr int columns_per_task = 32;
inline void schedule_a_column_at_a_time(GjpForwardFuncs &f, const CpuSimdParams &p) {
    using namespace Halide;
    Var rowo("rowo"), rowi("rowi"), column_block("column_block"), task("task");
    f.projection.split(f.row, rowo, rowi, p.vector_width, TailStrategy::GuardWithIf)
        .vectorize(rowi)
        .split(f.col, column_block, f.col, columns_per_task, TailStrategy::GuardWithIf);
    const Expr voxels = cast<int64_t>(f.volume_shape[0]) * f.volume_shape[1] * f.volume_shape[2];
    f.projection.specialize(voxels > Expr(int64_t(column_shared_cached_volume_voxels)))
        .reorder(rowi, rowo, f.col, f.angle, column_block)
        .fuse(f.angle, column_block, task)
        .parallel(task);
    f.projection.reorder(rowi, rowo, f.col, column_block, f.angle).fuse(column_block, f.angle, task).parallel(task);
    f.ray.compute_at(f.projection, f.col)
        .align_bounds(f.row, p.vector_width)
        .vectorize(f.row, p.vector_width, TailStrategy::RoundUp);
    keep_on_the_task_stack({f.ray});
}

// The column-shared form with a gather per row and plane (plane_block = 0 in
// generators/gjp_column_shared.h). With its volume lines prefetched four
// planes ahead (the generator's second lowering pass,
// schedules/plane_prefetch.h), gjp-lin S256 on the 2-core AMD EPYC Zen 5 VM
// (family 26 model 2), gjp bench --views 36 --runs 5, 2026-12-24: 2.60 ms
// per projection on AVX-512 (the runtime's pick; blocks of 8 6.81, RTK
// 41.55, the hand-written kernel 2.07: 0.80x), 3.74 on AVX2 (hand-written
// 2.86), 7.79 on SSE4.1. Before the prefetch, since its rows read their z
// window of the line by two dense loads and permutes (the first lowering
// pass, schedules/gather_instructions.h): 5.61 / 7.91 / 10.15 ms; before
// the windows 9.43 / 9.31. The plane loop kept to the column's own planes
// (the generator's third lowering pass, schedules/column_planes.h: the line
// was made, and prefetched, at every plane of the volume): 2-core AMD EPYC
// Zen 3 VM (family 25 model 1, AVX2 only), 2026-12-25, gjp bench --views 36
// --runs 7, three alternating runs: AVX2 8.50 / 9.51 / 8.62 -> 8.37 / 7.99 /
// 8.14 ms per projection (hand-written kernel 6.1-7.0 in the same runs).
// Earlier, with Halide's scalarised reads:
// gjp-lin 2.4 ms per projection on S128 (0.73 G/s), 17.6 ms on S256 (0.79
// G/s) on the AMD VM; 19.3 ms on S256 on the Intel Xeon VM (AVX-512), where
// the blocks below run at 13.2-16.8 ms. 8 and 16 rows per vector within
// noise of each other.
// Tried and measured on S256 (one core, CPU time per projection, same
// process, baseline 35.0 ms; plain C++ loop of Algorithm 1 90.1 ms): perf
// puts ~70% in the per-row z gather (index extraction + scalar loads: Halide
// 14 emits no gather instruction) and ~22% in making the line (volume loads).
// All of these were slower or no better, so the schedule above stays:
// - (z, z+1) packed as one uint64 line_pair per plane: 58.5 ms (the 64-bit
//   lanes go through general registers; the pair's clamped z+1 is not dense);
//   as float64 with likely() on the clamp: 48.5 ms;
// - both z neighbours from one index (line(base), line(base+1), selects):
//   38.2 ms (LLVM still extracts each index vector separately);
// - (2026-12-23, 2-core AMD EPYC Zen 3, AVX2, S128, 36 views) the ceiling
//   read from a second line shifted by one, line_next(fl) = line(fl + 1),
//   as the voxel-driven form does: the two lines' index vectors still
//   differ (their bounds are computed apart, even when both are bounded
//   alike), 16 extractions stay, no faster (1.74-1.80 ms against 1.74);
// - 2 or 4 detector columns per sampling-plane pass: 62.4 ms (the plane loop
//   is no longer trimmed to the column's range);
// - vector width 4 / 8 / 32: 35.2 / 35.5 / 37.8 ms;
// - prefetch(volume) one plane ahead: prefetches a whole-volume box per plane
//   (hence the lowering pass of schedules/plane_prefetch.h).
inline void schedule_cpu_simd_column_shared(GjpForwardFuncs &f, const CpuSimdParams &p) {
    using namespace Halide;
    Var lanes("lanes"), vectors("vectors");
    schedule_a_column_at_a_time(f, p);
    f.ray_sum.compute_at(f.projection, f.col)
        .align_bounds(f.row, p.vector_width)
        .vectorize(f.row, p.vector_width, TailStrategy::RoundUp);
    // Sampling planes outermost, so each plane's line is made once and then
    // read, from L1, by every row of the column.
    f.ray_sum.update()
        .split(f.row, vectors, lanes, p.vector_width, TailStrategy::RoundUp)
        .reorder(lanes, vectors, f.plane.x)
        .vectorize(lanes);
    // The line: dense loads along z, the volume's fastest axis; its buffer
    // is allocated once per column and reused by every plane. Its last
    // vector moves inwards (below the volume where the line is short, into
    // the zero slices the runtime adds there, column_shared_blocks.h), never
    // a scalar tail: the tail's 2 of 258 floats cost 3-5% of the time.
    f.line.store_at(f.projection, f.col)
        .compute_at(f.ray_sum, f.plane.x)
        .vectorize(f.z, p.vector_width, TailStrategy::ShiftInwards);
    // The in-plane neighbours of all the column's planes at once, vectorised
    // across planes, not again in each piece of the line's loop and of its
    // prefetch (schedules/plane_prefetch.h): 2.7 -> 2.55 ms on AVX-512,
    // 4.4 -> 4.0 on AVX2 (S256, 12 views, Zen 5).
    f.in_plane.compute_at(f.projection, f.col).vectorize(f.i_plane, p.vector_width, TailStrategy::RoundUp);
    keep_on_the_task_stack({f.ray_sum, f.line, f.in_plane});
}

// The column-shared form with blocks of sampling planes
// (plane_block > 0 in generators/gjp_column_shared.h). gjp-lin on S256, 2-core
// AMD EPYC (Zen 3) VM, AVX2, 8 rows per vector, gjp bench --views 36: 16.0 ms
// per projection (block 8; RTK 59.7 ms in the same run), 20.2 ms with blocks
// of 4 and 33.2 with blocks of 2 (2 of 8 lanes busy); 4, 16 and 32 rows per
// vector within 4% (gjp tune). On the 2-core Intel Xeon VM (AVX-512), quiet,
// gjp bench --views 12 --runs 7, three runs:
// 16.77 / 13.66 / 13.16 ms per projection against the plain C++ loop's
// 44.59 / 43.68 / 40.88 in the same runs (2.7x / 3.2x / 3.1x); the gather
// form above ran at 19.3 ms. On the slower Xeon VM @ 2.0 GHz (model 85,
// AVX-512), 2026-12-18, gjp bench --views 36, two runs: block 8 40.2 / 39.3
// ms on AVX-512 and 33.3 / 43.8 on AVX2, blocks of 4 68.3 / 63.7, where the
// hand-written AVX-512 kernel (tools/baselines/hand_simd.h: the rows' z
// window by two loads and permutes) takes 11.7 / 12.9 and RTK 195.3 (perf:
// most of the time in making and transposing the line tiles, the pointers of
// the unrolled tile spilled to the stack). Where the time went on the way
// (one core):
// - the line stored planes-fastest by strided stores: 2x slower than the
//   gather form (every store scalar);
// - tiles of 8 z: no better; tiles of 32: slower than 16;
// - a clamp or guard on the tiles' z (for their ends): every tile's volume
//   loads became gathers, 18-23 ms; bounding the line to the whole volume
//   height instead: 15-19 ms (more z per block than the rows read);
// - the in-plane neighbours recomputed (and clamped) in every tile: the
//   tiles' address arithmetic outweighed their loads.
inline void schedule_cpu_simd_plane_blocks(GjpForwardFuncs &f, const CpuSimdParams &p, int plane_block) {
    using namespace Halide;
    Var lane("lane");
    RVar block("block"), in_block("in_block");
    schedule_a_column_at_a_time(f, p);
    // The planes of a block are the SIMD lanes: each row's running sums
    // are kept per lane (rfactor) and added up at the end.
    Func per_lane = f.ray_sum.update()
                        .split(f.plane.x, block, in_block, plane_block, TailStrategy::GuardWithIf)
                        .rfactor(in_block, lane);
    f.ray_sum.compute_at(f.projection, f.col)
        .align_bounds(f.row, p.vector_width)
        .vectorize(f.row, p.vector_width, TailStrategy::RoundUp);
    f.ray_sum.update().vectorize(f.row, p.vector_width, TailStrategy::RoundUp);
    per_lane.compute_at(f.projection, f.col)
        .reorder_storage(lane, f.col, f.row, f.angle)  // a row's lanes dense
        .vectorize(lane);
    per_lane.update().reorder(lane, f.row, block).vectorize(lane);
    // Each row's window start: once per block, vectorised across the rows.
    f.window_base.compute_at(per_lane, block).vectorize(f.row, p.vector_width, TailStrategy::RoundUp);
    // The line of a block's planes: once per block, read by every row from
    // L1, stored with the planes fastest so that the rows' window loads are
    // dense. It is made z-fastest (dense volume loads) in 8 x block tiles
    // that stay in registers, and transposed there (the block transpose of
    // Halide's performance tests): a wrapper Func holds the transposed copy.
    const Var &z = f.z, &i_plane = f.i_plane;
    Var zo("zo"), zi("zi"), planes("planes"), lanes("lanes");
    Func line_by_planes = f.line.in(per_lane);
    // The in-plane neighbours of all the column's planes at once, vectorised
    // across planes: not again for every tile of the line.
    f.in_plane.compute_at(f.projection, f.col).vectorize(i_plane, p.vector_width, TailStrategy::RoundUp);
    // Tiles of column_shared_z_tile z values x one block of planes. The last
    // tile moves inwards (into the zero slices below the volume where the
    // column's z range is short), never guarded: a guard or a clamp would
    // turn every tile's loads into gathers.
    const int z_tile = column_shared_z_tile;
    line_by_planes.store_at(f.projection, f.col)
        .compute_at(per_lane, block)
        .reorder_storage(i_plane, z)
        .split(i_plane, planes, lanes, plane_block, TailStrategy::RoundUp)
        .split(z, zo, zi, z_tile, TailStrategy::ShiftInwards)
        .reorder(lanes, zi, zo, planes)
        .vectorize(lanes)
        .unroll(zi);
    f.line.compute_at(line_by_planes, zo).reorder(z, i_plane).vectorize(z, z_tile).unroll(i_plane);
    keep_on_the_task_stack({f.ray_sum, per_lane, f.window_base, line_by_planes, f.in_plane});
}

}  // namespace gjp
