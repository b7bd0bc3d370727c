#pragma once
// The plain C++ loop of Algorithm 1 (Dittmann 2016): the hand-written
// reference point the Halide schedules are measured against. One ray at a
// time, OpenMP over the rays of all projections, the sampling loop left to
// the compiler's auto-vectorisation (-O3 -march=x86-64-v3: AVX2 + FMA). No Halide.
//
// Written as one would by hand: the volume in the paper's layout (z fastest)
// with a zero border so that the four neighbours need no bounds test; the
// per-ray set-up (driving axis, increment, exact sampling range) in double;
// the sampling loop in float over precomputed strides, the same loop whichever
// axis drives.
#include <memory>
#include <string>

#include "gjp/arrays.h"
#include "gjp/scene.h"

namespace gjp {

// Holds the volume in its own layout so repeated runs (benchmarks) pay for the
// conversion once. model: "gjp-lin" | "gjp-spl".
class PlainLoopProjector {
public:
    PlainLoopProjector(const Volume &volume, const Scene &scene, const std::string &model);
    ~PlainLoopProjector();
    PlainLoopProjector(const PlainLoopProjector &) = delete;
    PlainLoopProjector &operator=(const PlainLoopProjector &) = delete;

    void run();
    const Projections &result() const;

private:
    struct State;
    std::unique_ptr<State> state_;
};

// One call: converts, projects, returns (angle, row, col; column fastest).
Projections plain_loop_forward(const Volume &volume, const Scene &scene, const std::string &model);

}  // namespace gjp
