#pragma once
// Tomographic reconstruction on top of the projectors: a linear-operator
// abstraction (forward projector + backprojector, on all views or a subset),
// the iterative methods SIRT, SART / OS-SART and CGLS, and FDK.
#include <array>
#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "arrays.h"
#include "forward.h"
#include "plan.h"
#include "ramp_filter.h"
#include "registry.h"
#include "scene.h"
#include "slabs.h"

namespace gjp {

// The scene restricted to some of its views, in the subset's order.
Scene restrict_views(const Scene &scene, const ViewSubset &views);
// n_subsets interleaved subsets (views j, j + n, j + 2n, ...), ordered so
// that consecutive subsets are far apart in angle (bit-reversed order of the
// subset index, the usual OS choice). Throws Error unless 1 <= n <= n_angles.
std::vector<ViewSubset> ordered_subsets(int64_t n_angles, int64_t n_subsets);

// A projection operator A (volume -> projections) with a backprojector B
// (projections -> volume; B = A^T for a matched pair), on volumes in its
// native layout (plan.h) and any subset of the views. The iterative methods
// keep their volumes native between calls, since they combine voxels only
// one by one; Volume (the file layout) is converted at the edges.
class LinearOperator {
public:
    virtual ~LinearOperator() = default;
    virtual const NativeLayout &layout() const = 0;
    virtual int64_t n_angles() const = 0;
    virtual int64_t rows() const = 0;
    virtual int64_t cols() const = 0;
    // A restricted to `views` of a native volume: views.size() images into out.
    virtual void forward(const float *native_volume, const ViewSubset &views, float *out) const = 0;
    // B restricted to `views` (projections: one image per entry) into the
    // interior of a native volume, which it overwrites.
    virtual void backward(const float *projections, const ViewSubset &views, float *native_volume) const = 0;
    // Whether B is the exact transpose of A (CGLS needs that).
    virtual bool matched() const = 0;

    std::array<int64_t, 3> volume_shape() const { return layout().order.to_world(layout().shape); }
    // In the file layout (a conversion each way per call).
    Projections forward(const Volume &volume, const ViewSubset &views) const;
    Volume backward(const Projections &projections, const ViewSubset &views) const;
    Projections forward(const Volume &volume) const { return forward(volume, all_views(n_angles())); }
    Volume backward(const Projections &p) const { return backward(p, all_views(n_angles())); }
};

// A through a forward plan, B through a backward plan of the same scene in
// the same axes (a voxel-driven backprojector, or the matched transpose of a
// forward model). Safe to share between threads (plan.h).
class ProjectorPair : public LinearOperator {
public:
    // Checks that both variants can run the scene (beam kind, limits, OpenCL).
    ProjectorPair(const Scene &scene, const Variant &forward, const Variant &backward);
    // In the pipelines' axes `order` (a block of a BlockedPair keeps its whole volume's).
    ProjectorPair(const Scene &scene, const Variant &forward, const Variant &backward, const AxisOrder &order);
    const NativeLayout &layout() const override { return forward_.layout(); }
    int64_t n_angles() const override { return forward_.scene().n_angles(); }
    int64_t rows() const override { return forward_.scene().detector.rows; }
    int64_t cols() const override { return forward_.scene().detector.cols; }
    void forward(const float *native_volume, const ViewSubset &views, float *out) const override;
    void backward(const float *projections, const ViewSubset &views, float *native_volume) const override;
    bool matched() const override;
    using LinearOperator::backward;
    using LinearOperator::forward;

private:
    ForwardPlan forward_;
    BackwardPlan backward_;
};

// The same operator on a volume too large for one pipeline call (a variant
// without large_buffers indexes at most 2 GiB per buffer), or whose calls
// should hold less: the volume is cut along the pipelines' x into blocks of
// at most `planes` planes (NativeLayout::block_x), and each block has its own
// pair of plans over its own grid, which wraps the block's floats. Forward:
// the sum of the blocks' projections (each block reads its own zero border,
// the zero exterior, as slabs.h explains); backward: each block's part of
// the whole. Both equal the one-call operator to float rounding. A block
// whose shape a variant's form cannot take runs on its model's generic
// variants. The iterates stay whole in memory.
class BlockedPair : public LinearOperator {
public:
    BlockedPair(const Scene &scene, const Variant &forward, const Variant &backward, int64_t planes);
    ~BlockedPair() override;
    const NativeLayout &layout() const override { return layout_; }
    int64_t n_angles() const override { return scene_.n_angles(); }
    int64_t rows() const override { return scene_.detector.rows; }
    int64_t cols() const override { return scene_.detector.cols; }
    void forward(const float *native_volume, const ViewSubset &views, float *out) const override;
    void backward(const float *projections, const ViewSubset &views, float *native_volume) const override;
    bool matched() const override;
    using LinearOperator::backward;
    using LinearOperator::forward;

private:
    Scene scene_;
    NativeLayout layout_;
    std::vector<std::unique_ptr<ProjectorPair>> blocks_;
};

// The planes along the pipelines' x of the largest block that the variants
// can take in one call (32-bit indexing: every buffer under 2 GiB) and whose
// calls' scratch (the generic CPU transposes' partial volumes) fits in
// `scratch_bytes`; the volume's extent where the whole volume fits.
int64_t block_planes(const Scene &scene, const Variant &forward, const Variant &backward, double scratch_bytes);

// The backprojector for a forward model: its matched transpose where one is
// compiled (in the fastest form that runs the scene), else (or when `model`
// is voxel_driven) the voxel-driven one. views_per_call: the views of its
// calls where they are fewer than the scene's (SART: 1; 0: all of them).
const Variant &default_backprojector(Model model, const Scene &scene, Backend backend, int64_t views_per_call = 0);

// ---- iterative methods ---------------------------------------------------

struct IterationReport {
    int iteration = 0;  // 1, 2, ...
    // ||b - A x||: after the iteration (CGLS, or exact_residual), else over
    // the sweep (SIRT, SART, OS-SART): each subset's residual as its update
    // measured it, just before applying it (for SIRT: the iterate before).
    double residual = 0.0;
    double seconds = 0.0;  // since the start of the run
};

struct IterativeOptions {
    int iterations = 10;                                    // at most this many sweeps
    double relaxation = 1.0;                                // lambda
    int64_t subsets = 1;                                    // OS-SART: views per update = n_angles / subsets
    bool nonnegative = false;                               // clamp x >= 0 after each update
    double time_limit_s = 0.0;                              // > 0: stop after the iteration that passes it
    std::function<void(const IterationReport &)> progress;  // called after each iteration
    // SIRT / OS-SART: measure ||b - A x|| after each iteration with a forward
    // projection of every view (else the sweep's own residual, for free).
    bool exact_residual = false;
    // SIRT / OS-SART: memory for the column sums of all subsets (0: half the
    // machine's); past it they are kept in 16 bits, then recomputed per visit.
    double column_sums_budget_bytes = 0.0;
};

struct IterativeResult {
    Volume volume;
    std::vector<IterationReport> history;
    bool stopped_by_time_limit = false;
    std::string column_sums;  // SIRT / OS-SART: "float32", "bfloat16" or "recomputed"
    // SIRT / OS-SART: where they were recomputed only for want of budget, the
    // bytes they would take in bfloat16 (else 0).
    double column_sums_bfloat16_bytes_short = 0.0;
    // Where the time went: the set-up before the first iteration (SIRT /
    // OS-SART: the row and column sums), and within the iterations the
    // operators' calls (forward, backward; column_sums: the backprojections
    // of ones where the sums are recomputed) and all else (element-wise passes).
    double setup_seconds = 0.0, forward_seconds = 0.0, backward_seconds = 0.0, column_sums_seconds = 0.0;
    double iteration_seconds = 0.0;
};

// SIRT: x += lambda C B R (b - A x), R = 1 / (A 1), C = 1 / (B 1); zero sums
// (rays that miss the volume, voxels no ray reaches) give zero updates.
// Starts from `initial` when it has the volume's shape, else from 0.
IterativeResult sirt(const LinearOperator &op, const Projections &b, const IterativeOptions &options,
                     const Volume &initial = Volume());
// OS-SART: the SIRT update per ordered subset of views (options.subsets);
// SART is OS-SART with one view per subset (subsets = n_angles).
IterativeResult os_sart(const LinearOperator &op, const Projections &b, const IterativeOptions &options,
                        const Volume &initial = Volume());
// How sirt_in_slabs goes through a scene within settings.memory_bytes: the
// column sums B 1 kept whole in "float32" or "bfloat16" where they fit in
// `column_sums_budget` (0: half the machine's memory) and in half the
// memory, else "recomputed" per slab in each iteration; and the update
// pass's slabs in what the sums leave. Error, naming the bytes, when not one
// plane fits.
struct SirtSlabPlan {
    std::string column_sums;
    double slab_bytes = 0.0;   // what the passes' buffers may take
    std::vector<ZSlab> slabs;  // of the update pass
};
SirtSlabPlan plan_sirt_in_slabs(const Scene &scene, const Variant &forward, const Variant &backward,
                                const SlabSettings &settings, double column_sums_budget);
// SIRT past memory, with the same iterates as sirt() on the pair (forward,
// backward) to float rounding: the iterate x in the file layout (every
// voxel; on entry the starting volume, as a zeroed memory-mapped .raw file
// is), gone through in z-slabs in every pass, so that only the projections
// (four stacks: the measurements, the row sums, the residual, ones) are
// held beside settings.memory_bytes, which takes the column sums where they
// fit (plan_sirt_in_slabs, within options.column_sums_budget_bytes; else
// they are remade per slab in each iteration, a second backprojection) and
// a slab's buffers, the slab's planes of a mapped x included.
// settings.progress runs after each slab of each pass (where a mapped x can
// let the slab's pages go), on_pass before each pass, with its name;
// result.volume stays empty.
//
// With `split`, the volume is split by z over several processes (MPI
// ranks): each runs sirt_in_slabs on its own planes (slab_scene of its part),
// and split->sum makes every forward projection the sum over all of them
// (the ray sums of the whole volume), split->largest the dust floor common
// to all; each process then holds its planes of the whole run's iterate.
struct SplitVolume {
    std::function<void(float *projections, size_t n)> sum;  // in place, over all the processes
    std::function<float(float)> largest;                    // the largest of every process's value
    std::function<double(double)> total;                    // the sum of every process's value
};
IterativeResult sirt_in_slabs(const Variant &forward, const Variant &backward, const Scene &scene, const Projections &b,
                              const IterativeOptions &options, float *x, const SlabSettings &settings,
                              const std::function<void(const std::string &pass)> &on_pass = {},
                              const SplitVolume *split = nullptr);
// CGLS past memory, with the same iterates as cgls() on the pair (forward,
// backward) to float rounding: the iterate and CGLS's two directions in the
// file layout (every voxel; x on entry the starting volume, as a zeroed
// memory-mapped .raw file is; s and p any values), gone through in z-slabs
// in every pass within settings.memory_bytes, beside three projection
// stacks (the measurements, the residual, A p) held whole. let_go(array,
// begin, n) runs once floats [begin, begin + n) of one of them are done
// with for the pass (where a mapped file can let their pages go);
// settings.progress after each slab of each projection pass. With `split`,
// as for sirt_in_slabs; split->total sums the norms of the directions.
// result.volume stays empty.
// How cgls_in_slabs goes through a scene within settings.memory_bytes: each
// pass's pipelines in a quarter of it, its element-wise passes by these
// slabs (the backward pass's). Error, naming the bytes, when not one plane
// fits, and where the pair is not matched.
std::vector<ZSlab> plan_cgls_in_slabs(const Scene &scene, const Variant &forward, const Variant &backward,
                                      const SlabSettings &settings);
struct CglsVolumes {
    float *x = nullptr, *s = nullptr, *p = nullptr;
    std::function<void(float *array, size_t begin, size_t n)> let_go;
};
IterativeResult cgls_in_slabs(const Variant &forward, const Variant &backward, const Scene &scene, const Projections &b,
                              const IterativeOptions &options, const CglsVolumes &volumes, const SlabSettings &settings,
                              const std::function<void(const std::string &pass)> &on_pass = {},
                              const SplitVolume *split = nullptr);
// CGLS on the normal equations A^T A x = A^T b (needs a matched pair;
// relaxation, subsets and nonnegative do not apply). Stops early when the
// gradient vanishes.
IterativeResult cgls(const LinearOperator &op, const Projections &b, const IterativeOptions &options,
                     const Volume &initial = Volume());

// ---- FDK -----------------------------------------------------------------

struct FdkOptions {
    FilterWindow window = FilterWindow::ram_lak;
    Backend backend = Backend::cpu;
};

// Feldkamp-Davis-Kress (Kak & Slaney 3.6): cosine-weight each pixel by the
// angle of its ray to the central ray (source to detector centre), ramp-
// filter the rows at the detector's spacing scaled to the rotation axis
// (SOD / SDD), backproject voxel-driven with the (SOD / U)^2 weight and the
// full-scan weight pi / n_angles (every ray of a 360 degree scan is seen
// twice). Parallel beams: plain FBP with the same filter and scan weight.
// Assumes views evenly spread over 360 degrees.
Volume fdk(const Projections &projections, const Scene &scene, const FdkOptions &options = FdkOptions());
// Its two steps, for a volume that is written slab by slab (past memory):
// the weighted and filtered projections, and their backprojection into
// `volume` (the file layout, every voxel written; a memory-mapped file, say)
// in one call, or in z-slabs (slabs.h) where one call cannot take the volume
// or `slabs` asks for them (planes > 0), within slabs.memory_bytes (0: half
// the machine's), telling slabs.progress after each.
Projections fdk_filtered(const Projections &projections, const Scene &scene, const FdkOptions &options);
void fdk_backproject(const Projections &filtered, const Scene &scene, const FdkOptions &options, float *volume,
                     const SlabSettings &slabs = SlabSettings());

// ---- measuring ------------------------------------------------------------

// 1 for the voxels whose centre projects onto every detector (inside the
// outer pixel centres) in front of the source: the field of view.
std::vector<uint8_t> field_of_view(const Scene &scene);
// ||test - reference|| / ||reference|| over the voxels where mask is 1
// (all voxels for an empty mask), in double. Throws Error on shape mismatch.
double relative_l2(const Volume &reference, const Volume &test, const std::vector<uint8_t> &mask = {});

}  // namespace gjp
