#include "ranks.h"

#include <algorithm>
#include <cstdio>
#include <cstdlib>
#include <vector>

#if GJP_WITH_MPI
#include <mpi.h>
#endif

namespace gjp::cli {

namespace {

bool started = false;
int my_rank = 0, n_ranks = 1;

#if GJP_WITH_MPI
// What one message carries at most (MPI counts are ints).
constexpr size_t kChunk = size_t(1) << 28;

// Whether a launcher (Open MPI's mpirun, MPICH's or a PMIx one) started us.
bool launched_by_mpirun() {
    for (const char *v : {"OMPI_COMM_WORLD_SIZE", "PMI_SIZE", "PMIX_RANK"})
        if (std::getenv(v)) return true;
    return false;
}
#endif

}  // namespace

void Ranks::start(int &argc, char **&argv) {
#if GJP_WITH_MPI
    if (!launched_by_mpirun()) return;
    MPI_Init(&argc, &argv);
    started = true;
    MPI_Comm_rank(MPI_COMM_WORLD, &my_rank);
    MPI_Comm_size(MPI_COMM_WORLD, &n_ranks);
#else
    (void)argc;
    (void)argv;
#endif
}

void Ranks::finish() {
#if GJP_WITH_MPI
    if (started) MPI_Finalize();
    started = false;
#endif
}

void Ranks::abort(int status) {
    std::fflush(stdout);
    std::fflush(stderr);
#if GJP_WITH_MPI
    if (started && n_ranks > 1) MPI_Abort(MPI_COMM_WORLD, status);
#endif
    std::exit(status);
}

int Ranks::rank() {
    return my_rank;
}
int Ranks::size() {
    return n_ranks;
}

void Ranks::sum(float *data, size_t n) {
#if GJP_WITH_MPI
    if (n_ranks == 1) return;
    for (size_t begin = 0; begin < n; begin += kChunk)
        MPI_Allreduce(MPI_IN_PLACE, data + begin, int(std::min(kChunk, n - begin)), MPI_FLOAT, MPI_SUM, MPI_COMM_WORLD);
#else
    (void)data;
    (void)n;
#endif
}

void Ranks::share_parts(float *data, const std::vector<size_t> &offset, const std::vector<size_t> &count) {
#if GJP_WITH_MPI
    if (n_ranks == 1) return;
    for (int r = 0; r < n_ranks; r++)
        for (size_t begin = 0; begin < count[size_t(r)]; begin += kChunk)
            MPI_Bcast(data + offset[size_t(r)] + begin, int(std::min(kChunk, count[size_t(r)] - begin)), MPI_FLOAT, r,
                      MPI_COMM_WORLD);
#else
    (void)data;
    (void)offset;
    (void)count;
#endif
}

float Ranks::largest(float value) {
#if GJP_WITH_MPI
    if (n_ranks > 1) MPI_Allreduce(MPI_IN_PLACE, &value, 1, MPI_FLOAT, MPI_MAX, MPI_COMM_WORLD);
#endif
    return value;
}

double Ranks::total(double value) {
#if GJP_WITH_MPI
    if (n_ranks > 1) MPI_Allreduce(MPI_IN_PLACE, &value, 1, MPI_DOUBLE, MPI_SUM, MPI_COMM_WORLD);
#endif
    return value;
}

void Ranks::gather_to_root(const float *mine, float *root_data, const std::vector<size_t> &offset,
                           const std::vector<size_t> &count, const std::function<void(size_t)> &landed) {
    if (my_rank == 0) {
        // (Rank 0's part may lie in place already: SIRT past memory.)
        if (mine != root_data + offset[0]) std::copy_n(mine, count[0], root_data + offset[0]);
        if (landed) landed(offset[0] + count[0]);
    }
#if GJP_WITH_MPI
    if (n_ranks == 1) return;
    // (Pieces of 64 MiB, on every rank alike: where rank 0 lets each go as
    // it lands, it holds one at a time.)
    constexpr size_t piece = size_t(1) << 24;
    for (int r = 1; r < n_ranks; r++)
        for (size_t begin = 0; begin < count[size_t(r)]; begin += piece) {
            const int n = int(std::min(piece, count[size_t(r)] - begin));
            if (my_rank == r) MPI_Send(mine + begin, n, MPI_FLOAT, 0, 0, MPI_COMM_WORLD);
            if (my_rank == 0) {
                MPI_Recv(root_data + offset[size_t(r)] + begin, n, MPI_FLOAT, r, 0, MPI_COMM_WORLD, MPI_STATUS_IGNORE);
                if (landed) landed(offset[size_t(r)] + begin + size_t(n));
            }
        }
#endif
}

void Ranks::parts(int64_t n, size_t unit, std::vector<size_t> &offset, std::vector<size_t> &count) {
    offset.clear();
    count.clear();
    for (int r = 0; r < n_ranks; r++) {
        const auto [begin, end] = part_of(n, r, n_ranks);
        offset.push_back(size_t(begin) * unit);
        count.push_back(size_t(end - begin) * unit);
    }
}

std::string ranks_text() {
    return Ranks::size() > 1 ? ", " + std::to_string(Ranks::size()) + " ranks" : "";
}

std::pair<int64_t, int64_t> part_of(int64_t n, int rank, int size) {
    return {n * rank / size, n * (rank + 1) / size};
}

namespace {

// This rank's part of `views`, and where every rank's images lie in a stack
// of all of them.
struct ViewParts {
    ViewSubset mine;
    size_t first = 0;  // index in `views` of the first of mine
    std::vector<size_t> offset, count;
};

ViewParts view_parts(const ViewSubset &views, size_t image) {
    ViewParts p;
    Ranks::parts(int64_t(views.size()), image, p.offset, p.count);
    const auto [begin, end] = part_of(int64_t(views.size()), Ranks::rank(), Ranks::size());
    p.mine.assign(views.begin() + begin, views.begin() + end);
    p.first = size_t(begin);
    return p;
}

}  // namespace

void RankSplitOperator::forward(const float *native_volume, const ViewSubset &views, float *out) const {
    const size_t image = size_t(rows() * cols());
    const ViewParts parts = view_parts(views, image);
    if (!parts.mine.empty()) op_.forward(native_volume, parts.mine, out + parts.first * image);
    Ranks::share_parts(out, parts.offset, parts.count);
}

void RankSplitOperator::backward(const float *projections, const ViewSubset &views, float *native_volume) const {
    const size_t image = size_t(rows() * cols());
    const ViewParts parts = view_parts(views, image);
    // (No views: the interior zeroed, as the plans do.)
    op_.backward(projections + parts.first * image, parts.mine, native_volume);
    Ranks::sum(native_volume, layout().size());
}

}  // namespace gjp::cli
