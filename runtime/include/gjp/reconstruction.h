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
#include "ramp_filter.h"
#include "registry.h"
#include "scene.h"

namespace gjp {

// The views of a scene an operator is applied to (indices into scene.views).
using ViewSubset = std::vector<int64_t>;
ViewSubset all_views(int64_t n_angles);
// The scene restricted to some of its views, in the subset's order.
Scene restrict_views(const Scene &scene, const ViewSubset &views);
// n_subsets interleaved subsets (views j, j + n, j + 2n, ...), ordered so
// that consecutive subsets are far apart in angle (bit-reversed order of the
// subset index, the usual OS choice). Throws Error unless 1 <= n <= n_angles.
std::vector<ViewSubset> ordered_subsets(int64_t n_angles, int64_t n_subsets);

// A projection operator A (volume -> projections) with a backprojector B
// (projections -> volume; B = A^T for a matched pair).
class LinearOperator {
public:
    virtual ~LinearOperator() = default;
    virtual std::array<int64_t, 3> volume_shape() const = 0;
    virtual int64_t n_angles() const = 0;
    virtual int64_t rows() const = 0;
    virtual int64_t cols() const = 0;
    // A restricted to `views`: one projection per entry of `views`.
    virtual Projections forward(const Volume &volume, const ViewSubset &views) const = 0;
    // B restricted to `views`; `projections` holds one image per entry.
    virtual Volume backward(const Projections &projections, const ViewSubset &views) const = 0;
    // Whether B is the exact transpose of A (CGLS needs that).
    virtual bool matched() const = 0;

    Projections forward(const Volume &volume) const { return forward(volume, all_views(n_angles())); }
    Volume backward(const Projections &p) const { return backward(p, all_views(n_angles())); }

    // The operator on volumes held in its own voxel order, where its
    // pipelines read and write them. The iterative methods keep their
    // volumes so between calls, since they combine voxels only one by one:
    // at S256 the two layout conversions per SART update cost more than its
    // forward projection. The defaults hold voxels in the file layout.
    virtual std::vector<float> to_native(const Volume &volume) const { return volume.data; }
    virtual Volume from_native(const std::vector<float> &voxels) const;
    virtual Projections forward_native(const std::vector<float> &voxels, const ViewSubset &views) const {
        return forward(from_native(voxels), views);
    }
    virtual std::vector<float> backward_native(const Projections &projections, const ViewSubset &views) const {
        return to_native(backward(projections, views));
    }
};

// A through a compiled forward variant, B through a backprojector variant
// (voxel-driven, or the matched transpose of a forward model).
class ProjectorPair : public LinearOperator {
public:
    // Checks that both variants can run the scene (beam kind, limits, OpenCL).
    ProjectorPair(const Scene &scene, const Variant &forward, const Variant &backward);
    std::array<int64_t, 3> volume_shape() const override { return scene_.volume.shape; }
    int64_t n_angles() const override { return scene_.n_angles(); }
    int64_t rows() const override { return scene_.detector.rows; }
    int64_t cols() const override { return scene_.detector.cols; }
    Projections forward(const Volume &volume, const ViewSubset &views) const override;
    Volume backward(const Projections &projections, const ViewSubset &views) const override;
    bool matched() const override;
    // Native order: z fastest in the pipelines' axes (pipeline_axes of the
    // scene, the same for every view subset), without the border.
    // The forward pipeline's bordered volume stays allocated between calls
    // (so a ProjectorPair is not for use from several threads at once).
    std::vector<float> to_native(const Volume &volume) const override;
    Volume from_native(const std::vector<float> &voxels) const override;
    Projections forward_native(const std::vector<float> &voxels, const ViewSubset &views) const override;
    std::vector<float> backward_native(const Projections &projections, const ViewSubset &views) const override;
    using LinearOperator::backward;
    using LinearOperator::forward;

private:
    Scene scene_;
    AxisOrder axes_;
    const Variant *forward_, *backward_;
    mutable std::shared_ptr<ForwardProjector> resident_forward_;  // made on first use
};

// The backprojector for a forward model: its matched transpose where one is
// compiled (in the fastest form that runs the scene, pick_backprojector),
// else (or when `model` is "voxel-driven") the voxel-driven one.
const Variant &default_backprojector(const std::string &model, const Scene &scene, const std::string &backend);

// ---- iterative methods ---------------------------------------------------

struct IterationReport {
    int iteration = 0;      // 1, 2, ...
    double residual = 0.0;  // ||b - A x|| after the iteration
    double seconds = 0.0;   // since the start of the run
};

struct IterativeOptions {
    int iterations = 10;                                    // at most this many sweeps
    double relaxation = 1.0;                                // lambda
    int64_t subsets = 1;                                    // OS-SART: views per update = n_angles / subsets
    bool nonnegative = false;                               // clamp x >= 0 after each update
    double time_limit_s = 0.0;                              // > 0: stop after the iteration that passes it
    std::function<void(const IterationReport &)> progress;  // called after each iteration
    // SIRT / OS-SART: memory for the column sums of all subsets (0: half the
    // machine's); past it they are kept in 16 bits, then recomputed per visit.
    double column_sums_budget_bytes = 0.0;
};

struct IterativeResult {
    Volume volume;
    std::vector<IterationReport> history;
    bool stopped_by_time_limit = false;
    std::string column_sums;  // SIRT / OS-SART: "float32", "bfloat16" or "recomputed"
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
// CGLS on the normal equations A^T A x = A^T b (needs a matched pair;
// relaxation, subsets and nonnegative do not apply). Stops early when the
// gradient vanishes.
IterativeResult cgls(const LinearOperator &op, const Projections &b, const IterativeOptions &options,
                     const Volume &initial = Volume());

// ---- FDK -----------------------------------------------------------------

struct FdkOptions {
    FilterWindow window = FilterWindow::ram_lak;
    std::string backend = "cpu";
};

// Feldkamp-Davis-Kress (Kak & Slaney 3.6): cosine-weight each pixel by the
// angle of its ray to the central ray (source to detector centre), ramp-
// filter the rows at the detector's spacing scaled to the rotation axis
// (SOD / SDD), backproject voxel-driven with the (SOD / U)^2 weight and the
// full-scan weight pi / n_angles (every ray of a 360 degree scan is seen
// twice). Parallel beams: plain FBP with the same filter and scan weight.
// Assumes views evenly spread over 360 degrees.
Volume fdk(const Projections &projections, const Scene &scene, const FdkOptions &options = FdkOptions());

// ---- measuring ------------------------------------------------------------

// 1 for the voxels whose centre projects onto every detector (inside the
// outer pixel centres) in front of the source: the field of view.
std::vector<uint8_t> field_of_view(const Scene &scene);
// ||test - reference|| / ||reference|| over the voxels where mask is 1
// (all voxels for an empty mask), in double. Throws Error on shape mismatch.
double relative_l2(const Volume &reference, const Volume &test, const std::vector<uint8_t> &mask = {});

}  // namespace gjp
