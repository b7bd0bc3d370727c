#pragma once
// What every iterative method shares, in memory (iterative_methods.cpp) or in
// z-slabs (sirt_in_slabs.cpp): its options checked, the inverted sums with
// their dust floor, its clock, and the record of each iteration.
#include <chrono>
#include <cmath>
#include <string>
#include <vector>

#include "elementwise.h"
#include "gjp/error.h"
#include "gjp/reconstruction.h"
#include "parallel_for.h"

namespace gjp::detail {

// Measured projections of n_angles x rows x cols, finite.
inline void check_measurements(const Projections &b, int64_t n_angles, int64_t rows, int64_t cols) {
    if (b.n_angles != n_angles || b.rows != rows || b.cols != cols)
        throw Error("measured projections of " + std::to_string(b.n_angles) + "x" + std::to_string(b.rows) + "x" +
                    std::to_string(b.cols) + " do not match the scene's " + std::to_string(n_angles) + "x" +
                    std::to_string(rows) + "x" + std::to_string(cols) + " (projections x rows x cols)");
    for (float v : b.data)
        if (!std::isfinite(v)) throw Error("the measured projections hold NaN or Inf");
}

inline void check_options(const IterativeOptions &o) {
    if (o.iterations < 0) throw Error("the number of iterations must be >= 0");
    if (!std::isfinite(o.relaxation) || o.relaxation <= 0.0 || o.relaxation >= 2.0)
        throw Error("the relaxation must lie in (0, 2), got " + std::to_string(o.relaxation));
    if (!std::isfinite(o.time_limit_s) || o.time_limit_s < 0.0) throw Error("the time limit must be >= 0 seconds");
}

// 1 / s in place, 0 at and below the dust floor of the largest (and where
// s is not finite).
inline void invert_sums(std::vector<float> &s) {
    const float floor = largest_finite(s.data(), int64_t(s.size())) * kDustFraction;
    parallel_for(int64_t(s.size()), [&](int64_t begin, int64_t end) {
        invert_above(s.data() + begin, end - begin, floor, s.data() + begin);
    });
}

struct Clock {
    std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
    double seconds() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); }
};

// Records an iteration; true when the run should stop for time.
inline bool record(IterativeResult &result, const IterativeOptions &o, int iteration, double residual,
                   const Clock &clock) {
    IterationReport r{iteration, residual, clock.seconds()};
    result.history.push_back(r);
    if (o.progress) o.progress(r);
    if (o.time_limit_s > 0.0 && r.seconds >= o.time_limit_s) {
        result.stopped_by_time_limit = true;
        return true;
    }
    return false;
}

}  // namespace gjp::detail
