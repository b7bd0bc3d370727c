#pragma once
// The processes of one gjp run: several MPI ranks under `mpirun -np R gjp
// ...` (where gjp was built with MPI, GJP_WITH_MPI), else one. Only the
// commands that split their work use them: `project` splits the views,
// `backproject` the volume's z planes (each rank a slab, gjp/slabs.h), and
// `reconstruct` the views of every projection and backprojection
// (RankSplitOperator), or, for SIRT past memory, the volume's z planes
// (SplitVolume, gjp/reconstruction.h). Rank 0 writes the files.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "gjp/reconstruction.h"

namespace gjp::cli {

class Ranks {
public:
    // MPI_Init where mpirun (or another launcher) started this process; one
    // rank otherwise. Call once, first thing in main.
    static void start(int &argc, char **&argv);
    static void finish();  // MPI_Finalize, where started
    // Ends every rank with `status` (MPI_Abort where there are several), so
    // that no rank waits for one that failed.
    [[noreturn]] static void abort(int status);

    static int rank();
    static int size();
    static bool is_root() { return rank() == 0; }

    // Every rank's `data` becomes the sum over ranks of it (n floats).
    static void sum(float *data, size_t n);
    // The largest of every rank's `value`, and the sum of them, on every rank.
    static float largest(float value);
    static double total(double value);
    // data[offset[r] .. offset[r] + count[r]) of rank r's copy goes to every
    // rank: the parts of an array each rank filled.
    static void share_parts(float *data, const std::vector<size_t> &offset, const std::vector<size_t> &count);
    // Rank r's `mine` (count[r] floats) lands at root_data + offset[r] on
    // rank 0 (root_data is used there only). On rank 0, `landed(end)` says
    // after each piece that root_data[0 .. end) is complete (the parts
    // arrive in rank order), so that a memory-mapped output can let it go.
    static void gather_to_root(const float *mine, float *root_data, const std::vector<size_t> &offset,
                               const std::vector<size_t> &count, const std::function<void(size_t end)> &landed = {});
    // offset[r], count[r] of parts of sizes part_of(n, r, size()) times `unit`.
    static void parts(int64_t n, size_t unit, std::vector<size_t> &offset, std::vector<size_t> &count);
};

// ", 3 ranks" under mpirun, "" for one process: for the summary lines.
std::string ranks_text();

// The part of n items rank r of `size` takes: [begin, end), contiguous, in
// rank order, sizes differing by one at most.
std::pair<int64_t, int64_t> part_of(int64_t n, int rank, int size);

// A linear operator whose projections and backprojections are split over the
// ranks by views: each rank runs its part of the views through `op`; the
// projections are shared with every rank and the backprojections summed, so
// every rank holds what one process would (to float reassociation).
class RankSplitOperator : public LinearOperator {
public:
    explicit RankSplitOperator(const LinearOperator &op) : op_(op) {}
    const NativeLayout &layout() const override { return op_.layout(); }
    int64_t n_angles() const override { return op_.n_angles(); }
    int64_t rows() const override { return op_.rows(); }
    int64_t cols() const override { return op_.cols(); }
    void forward(const float *native_volume, const ViewSubset &views, float *out) const override;
    void backward(const float *projections, const ViewSubset &views, float *native_volume) const override;
    bool matched() const override { return op_.matched(); }
    using LinearOperator::backward;
    using LinearOperator::forward;

private:
    const LinearOperator &op_;
};

}  // namespace gjp::cli
