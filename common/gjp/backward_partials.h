#pragma once
// The partial volumes of the generic CPU backprojector: it scatters each
// share of the detector columns and views into a volume of its own and sums
// them into the output at the end, so a call holds this many volumes more
// than its output (in one buffer). The schedule sets it
// (schedules/cpu_simd_backward.h); the runtime sizes slabs by it
// (runtime/src/slabs.cpp).
namespace gjp {

constexpr int cpu_backward_workers = 4;

}  // namespace gjp
