#pragma once
// A hand-written SIMD baseline of GJP-lin (Dittmann 2016) for circular (and
// helical) scans: what an expert writes with intrinsics for the column-shared
// case, as a second reference point for the benchmark (`gjp bench` rows
// hand_simd_gjp_lin_avx2 / hand_simd_gjp_lin_avx512). No Halide.
//
// The same projector as the plain loop (plain_loop.h) to float rounding: the
// same padded z-fastest volume with its zero border, the same double-precision
// per-ray set-up (driving axis, increments, exact sampling range), the same
// sampling planes, neighbours and weights. What differs is the order of work:
// where the detector rows step along z and z never drives, the rays of one
// detector column share their in-plane path (driving axis, sampling planes,
// in-plane neighbours and weights). Per column and sampling plane p the
// in-plane pair is interpolated once into a line over all z,
//     line[z] = w_a V(p, a0, z) + (1 - w_a) V(p, a0 + 1, z)   (dense loads along z),
// and each row then interpolates only along z,
//     sample_r = w_z line[floor z_r(p)] + (1 - w_z) line[floor z_r(p) + 1].
// The rows of a column are adjacent in z, so W consecutive rows (8 with AVX2,
// 16 with AVX-512) read a short window of the line: two dense loads and
// permutes (AVX2: _mm256_permutevar8x32_ps of both halves and a blend over a
// 16-float window; AVX-512: _mm512_permutex2var_ps over a 32-float window)
// instead of a gather. A vector whose rows span more than the window (rows
// more than about two voxels apart in z) takes a gather instead, so any row
// spacing is exact; only slower. All row vectors of a column advance together
// plane by plane (their accumulators and the line stay in L1); the next
// plane's line is made while the rows read this one's (two line buffers), and
// the volume rows of the plane 4 ahead are prefetched (software prefetch: each
// plane reads at a new place, a driving-axis stride away).
// Clipping: the sampling range is the exact one of the plain loop's set-up
// from the in-plane bounds and the cone's source-to-pixel segment, the same
// for every row of the column; the z part of the plain loop's exact range is
// replaced by clamping z into [-1, Nz] (the zero exterior, docs/conventions.md:
// a clamped sample reads only zero-border values, so it adds exactly 0).
//
// Scenes: only those whose detector columns share their in-plane line
// (gjp::analyse_scene's columns_share_in_plane_line: rows step along one
// volume axis that never drives a ray; scans about x or y are relabelled as
// the runtime does, pipeline_axes). Any other scene (tilted detector, random
// cone_vec geometry, cone so wide that the rotation axis drives) is REFUSED
// with a gjp::Error naming why; there is no fall-back to the plain loop (a
// benchmark row must time what its name says).
//
// ISA: compiled with function target attributes (no -march=native for this
// file) and dispatched at run time (__builtin_cpu_supports): isa = "avx2"
// (AVX2 + FMA), "avx512" (AVX-512F), or "" = the widest this CPU runs. An ISA
// this CPU does not run is refused with a gjp::Error.
// Threads: OpenMP over (block of columns, projection), projections inner.
// Models: "gjp-lin" (the benchmark's), and "gjp-spl" (the same loop with the
// cubic weights of Eq. 14).
//
// Measured: `gjp bench --scene S256 --views 36 --runs 5 --cpu-only --no-backward
// --only gjp_lin_cone_cpu,gjp_spl_cone_cpu,plain_loop,hand_simd,rtk`, one run,
// ms per projection (median of 5 after a warm-up), all rows in the same run:
// Intel(R) Xeon(R) Processor @ 2.00GHz (family 6 model 85, 2 vCPUs,
// AVX-512F), 2 OpenMP threads, g++ 12.2, machine otherwise quiet (load 2):
//   hand_simd_gjp_lin_avx512                      11.7
//   hand_simd_gjp_lin_avx2                        17.5
//   Halide gjp_lin_cone_cpu_columns (AVX2)        33.3  (a second run: 43.8)
//   Halide gjp_lin_cone_cpu_columns_avx512        40.2  (a second run: 39.3)
//   Halide gjp_lin_cone_cpu_avx512 (generic)      83.4
//   plain_loop_gjp_lin                           142.4
//   RTK Joseph (itk-rtk 5.4.7, 2 threads)        195.3
// (All rows the same error against analytic, 0.00971.) AVX-512 12x the plain
// loop and 2.9-3.4x the Halide column-shared rows on this machine.
// Where the time goes (one thread, AVX-512, CPU time, loaded machine): about
// half is streaming the volume: each projection reads all of it (64 MiB,
// which no cache here holds) and one core streams ~5 GB/s here (~13 ms per
// projection); the other half the per-row z interpolation (~11 ms,
// ~900 k row vectors per projection). The two overlap poorly even with the
// software prefetch; reusing the volume across views (blocking the planes
// over several views) would be the next step, not done here.
// What each of its decisions is worth, 2-core AMD EPYC Zen 5 VM (family 26
// model 2), AVX-512, gjp bench --scene S256 --views 12 --runs 3, against
// 2.14-2.20 ms per projection, each change alone, two runs (2026-12-24, not
// kept): no software prefetch 5.00-5.36 ms (2.3x); the line made over all z
// rather than the rows' z range 2.05-2.11; the plane's line made just
// before its rows, into one buffer, instead of the next plane's into a
// second while the rows read this one's, 1.98-2.00 (so the double buffer
// buys nothing on this CPU).
#include <memory>
#include <string>
#include <vector>

#include "gjp/arrays.h"
#include "gjp/scene.h"

namespace gjp {

// The instruction sets the hand SIMD projector runs on this CPU, widest first
// ("avx512", "avx2"); empty where neither.
std::vector<std::string> hand_simd_isas();

// Why the hand SIMD projector refuses the scene ("" where it takes it).
std::string hand_simd_refusal(const Scene &scene);

// Holds the volume in its own layout so repeated runs (benchmarks) pay for the
// conversion once. Throws gjp::Error for a scene it does not handle
// (hand_simd_refusal), an ISA this CPU does not run, or an unknown model.
class HandSimdProjector {
public:
    HandSimdProjector(const Volume &volume, const Scene &scene, const std::string &isa = "",
                      const std::string &model = "gjp-lin");
    ~HandSimdProjector();
    HandSimdProjector(const HandSimdProjector &) = delete;
    HandSimdProjector &operator=(const HandSimdProjector &) = delete;

    void run();
    const Projections &result() const;
    // The instruction set it runs: "avx2" or "avx512".
    const std::string &isa() const;

private:
    struct State;
    std::unique_ptr<State> state_;
};

// One call: converts, projects, returns (angle, row, col; column fastest).
Projections hand_simd_forward(const Volume &volume, const Scene &scene, const std::string &isa = "",
                              const std::string &model = "gjp-lin");

}  // namespace gjp
