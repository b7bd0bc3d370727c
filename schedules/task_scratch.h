#pragma once
// Where a CPU schedule keeps the buffers it makes per column or per vector of
// rays (the rays' set-up, their running sums, a column's in-plane pairs and
// line): on the stack of the task that makes them.
//
// Their sizes are known only at run time (the detector's rows, the column's
// sampling planes), so Halide would otherwise malloc and free each of them
// for every column or vector: 19 to 23 calls per column. 2-core AMD EPYC
// Zen 5 VM (family 26 model 2), gjp-lin column-shared gather, AVX-512,
// 2026-12-25, gjp bench --scaling 64,256 --rounds 3 --views 36 --runs 5,
// four alternating runs: S64 0.097-0.123 -> 0.071-0.096 ms per projection
// (malloc and free had taken 15% of the pipeline's samples), S256 unchanged
// within noise (3.9-5.1 ms both). At S1024 a column's buffers take about
// 90 KB of a task's stack, on a detector of 8192 rows about half a megabyte
// (`gjp project` of such a scan ran); Linux threads get 8 MB.
#include <initializer_list>

#include "Halide.h"

namespace gjp {

inline void keep_on_the_task_stack(std::initializer_list<Halide::Func> scratch) {
    for (Halide::Func f : scratch) f.store_in(Halide::MemoryType::Stack);
}

}  // namespace gjp
