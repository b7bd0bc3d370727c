#pragma once
// CPU-SIMD schedule of the voxel-driven backprojector (generators/voxel_driven.h).
#include "../generators/voxel_driven.h"
#include "Halide.h"
#include "vector_width.h"

namespace gjp {

struct VoxelDrivenCpuParams {
    int vector_width;  // voxels along z per SIMD vector
};

// 2.0 s for S64 (64^3 voxels x 360 views, 0.048 G voxel updates/s) on the
// 2-core AMD EPYC development VM (AVX2 + FMA, target host) under a load
// average of ~9 from other jobs (about a quarter of the machine); median of 3.
// The four bilinear reads per voxel are computed-index loads, which Halide 14
// scalarises on x86: they, not the arithmetic, bound this schedule.
// With the projections copied rows-fastest with their zero border (below):
// FDK (ram-lak) of S128, 360 views, on the 2-core Intel Xeon VM @ 2.0 GHz
// (model 85; this variant's target AVX2), 2026-12-18, three runs alternating
// with the previous build beside a CI job: 10.0 -> 6.7 s (medians), the
// same volume bit for bit.
inline void schedule_voxel_driven_cpu_simd(VoxelDrivenFuncs &f, Halide::Func output, const VoxelDrivenCpuParams &p,
                                           bool column_shared = false) {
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
    f.backprojection.update().reorder(f.z, f.y, f.view).vectorize(f.z, p.vector_width, TailStrategy::GuardWithIf);
    output.vectorize(f.z, p.vector_width, TailStrategy::GuardWithIf);
    // The projections copied once per call, rows fastest, with the zero
    // border the interpolation reads: a vector of voxels along z (in a
    // circular scan, neighbouring rows of one detector column) then reads
    // neighbouring addresses, and no read tests the detector's edges.
    f.projection_value.compute_root().reorder_storage(f.row, f.col, f.angle).parallel(f.angle);
    if (column_shared) {
        // The column-shared form: 2-core AMD EPYC VM (family 25 model 17,
        // Zen 4; this variant's target AVX2), 2026-12-21, S128's scan about y
        // (scripts/reconstruction-vs-rtk.sh's rows), all 360 views, gjp bench
        // --only voxel_driven --runs 5, one run: 4.79 ms per projection
        // against the generic gather's 8.32 (medians; 1.7x). Same machine
        // type and command, 2026-12-21, a later and quieter session: 2.61 ms
        // against the generic's 4.56; with each line's row and distance
        // taken as affine in z (line_rows: per voxel two multiply-adds and a
        // division instead of three dot products and two divisions), 1.89
        // against 4.18 (1.38x on the form itself). What is left is the two
        // reads per voxel, which Halide 14 scalarises (eight index
        // extractions and loads each). Tried right after: the line's rows
        // packed in pairs, (row, row + 1) in 64 bits, so that each voxel
        // reads once: 4.48 ms against the generic's 6.86 in one run of a
        // by then slower VM (0.65 of it, against 0.45 without): not kept.
        // 2026-12-23, 2-core AMD EPYC Zen 3 VM (AVX2 only), same command,
        // four alternating runs each: the second row read from the line
        // shifted by one (column_line_next) at the first's index, so that
        // LLVM extracts one index vector for both reads (8 extractions per
        // 8 voxels where it made 16; 65 instructions in the loop, from 80):
        // 2.40 -> 1.89 ms per projection (medians).
        // Per voxel line and view, its column's line along the rows: dense
        // vector loads of the rows-fastest copy, on the stack (a few KB; a
        // heap allocation per line and view would cost more than it).
        f.column_line.compute_at(f.backprojection, f.y)
            .vectorize(f.row, p.vector_width, TailStrategy::RoundUp)
            .store_in(MemoryType::Stack);
        // ... and the same line shifted by one row (a copy, dense).
        f.column_line_next.compute_at(f.backprojection, f.y)
            .vectorize(f.row, p.vector_width, TailStrategy::RoundUp)
            .store_in(MemoryType::Stack);
        // ... and its row and distance along z, once per line and view.
        f.line_rows.compute_at(f.backprojection, f.y);
    }
}

}  // namespace gjp
