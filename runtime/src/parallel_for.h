#pragma once
// Data-parallel loops of the runtime, on Halide's own thread pool.
//
// Reconstruction alternates short pipeline calls (one view per SART update)
// with element-wise loops over volumes and projections. With OpenMP for the
// loops, its idle threads spin while the pipeline's Halide threads work, and
// took about a third of the two cores (S64 SART: 7.5 s against 5.2 s with
// OMP_WAIT_POLICY=passive). One pool for both avoids that.
#include <HalideRuntime.h>

#include <algorithm>
#include <cstdint>
#include <vector>

namespace gjp::detail {

// Calls body(begin, end) on disjoint chunks covering [0, n), in parallel.
// The body must not throw (it runs inside Halide's C thread pool). `grain`:
// the fewest items a chunk is worth (cheap items: 1024, the default; an item
// that is a whole line or plane of a volume: 1).
template <typename Body>
void parallel_for(int64_t n, const Body &body, int64_t grain = 1024) {
    if (n <= 0) return;
    // A few chunks per thread, for balance; never chunks of less than a grain.
    const int chunks = int(std::min<int64_t>(n, std::max<int64_t>(1, std::min<int64_t>(64, n / grain))));
    struct Closure {
        const Body *body;
        int64_t n;
        int chunks;
    } closure{&body, n, chunks};
    auto task = [](void *, int chunk, uint8_t *data) -> int {
        const Closure &c = *reinterpret_cast<const Closure *>(data);
        (*c.body)(c.n * chunk / c.chunks, c.n * (chunk + 1) / c.chunks);
        return 0;
    };
    halide_do_par_for(nullptr, task, 0, chunks, reinterpret_cast<uint8_t *>(&closure));
}

// term(0) combined with term(1), ... term(n - 1), starting from `identity`,
// in parallel: fixed chunks, each reduced in order, then the chunks in
// order, so the result does not depend on the thread count.
template <typename T, typename Term, typename Combine>
T parallel_reduce(int64_t n, T identity, const Term &term, const Combine &combine) {
    constexpr int64_t chunk = 1 << 16;
    const int64_t chunks = (n + chunk - 1) / chunk;
    std::vector<T> partial(size_t(std::max<int64_t>(chunks, 0)), identity);
    parallel_for(
        chunks,
        [&](int64_t begin, int64_t end) {
            for (int64_t c = begin; c < end; c++) {
                T r = identity;
                for (int64_t i = c * chunk; i < std::min(n, (c + 1) * chunk); i++) r = combine(r, term(i));
                partial[size_t(c)] = r;
            }
        },
        /*grain=*/1);
    T r = identity;
    for (const T &p : partial) r = combine(r, p);
    return r;
}

// The sum of term(i) over [0, n) in double.
template <typename Term>
double parallel_sum(int64_t n, const Term &term) {
    return parallel_reduce(n, 0.0, term, [](double a, double b) { return a + b; });
}

}  // namespace gjp::detail
