// SIRT past memory: the iterate in the file layout (a memory-mapped .raw
// file, say), gone through in z-slabs (slabs.h) in every pass.
//
// Each iteration is one forward pass over the slabs (A x, summed into the
// projections) and one update pass: per slab, its part of B R (b - A x)
// (slabs.h: the backprojection into a slab is that slab's part of the whole
// one), then x += lambda C c there. The column sums B 1 are made at set-up
// and kept whole in float32 or bfloat16 where they fit; else each slab's
// are remade in every iteration, a second backprojection, under the dust
// floor of their largest found at set-up (the CPU transposes are
// deterministic, so every remake gives the same sums).
#include <algorithm>
#include <cmath>
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "elementwise.h"
#include "gjp/error.h"
#include "gjp/reconstruction.h"
#include "gjp/slabs.h"
#include "iteration_steps.h"
#include "parallel_for.h"

namespace gjp {

namespace {

// What one pipeline's buffers (at least a slab in the pipeline layout) may
// take of `bytes`: a quarter. Beside them are held a slab's correction and
// its column sums (the file layout, one such slab each, throughout) and the
// slab's planes of the mapped iterate.
double pipeline_share(double bytes) {
    return 0.25 * bytes;
}

// The update pass's slabs within `bytes`; Error unless both passes' slabs
// take at least one plane there.
std::vector<ZSlab> update_slabs(const Scene &scene, const Variant &forward, const Variant &backward,
                                const SlabSettings &settings, double bytes) {
    SlabSettings share = settings;
    share.memory_bytes = pipeline_share(bytes);
    plan_z_slabs(scene, forward, share);
    return plan_z_slabs(scene, backward, share);
}

}  // namespace

SirtSlabPlan plan_sirt_in_slabs(const Scene &scene, const Variant &forward, const Variant &backward,
                                const SlabSettings &settings, double column_sums_budget) {
    const double voxels = double(scene.volume.voxels());
    const double budget =
        std::min(column_sums_budget > 0.0 ? column_sums_budget : default_memory_limit(), 0.5 * settings.memory_bytes);
    SirtSlabPlan plan;
    for (const auto &[storage, bytes] : {std::pair<const char *, double>{"float32", 4.0 * voxels},
                                         std::pair<const char *, double>{"bfloat16", 2.0 * voxels}}) {
        if (bytes > budget) continue;
        try {
            plan.slabs = update_slabs(scene, forward, backward, settings, settings.memory_bytes - bytes);
        } catch (const Error &) {
            continue;  // (not one plane beside them: kept smaller, or remade)
        }
        plan.column_sums = storage;
        plan.slab_bytes = settings.memory_bytes - bytes;
        return plan;
    }
    plan.column_sums = "recomputed";
    plan.slab_bytes = settings.memory_bytes;
    plan.slabs = update_slabs(scene, forward, backward, settings, settings.memory_bytes);
    return plan;
}

IterativeResult sirt_in_slabs(const Variant &forward, const Variant &backward, const Scene &scene, const Projections &b,
                              const IterativeOptions &o, float *x, const SlabSettings &settings,
                              const std::function<void(const std::string &)> &on_pass, const SplitVolume *split) {
    auto pass = [&](const std::string &what) {
        if (on_pass) on_pass(what);
    };
    detail::check_measurements(b, scene.n_angles(), scene.detector.rows, scene.detector.cols);
    detail::check_options(o);
    if (forward.direction != Direction::forward || backward.direction != Direction::backward)
        throw Error("SIRT in slabs takes a forward projector and a backprojector, got " + forward.name + " and " +
                    backward.name);
    const detail::Clock clock;
    IterativeResult result;
    const SirtSlabPlan plan = plan_sirt_in_slabs(scene, forward, backward, settings, o.column_sums_budget_bytes);
    const std::vector<ZSlab> &slabs = plan.slabs;
    result.column_sums = plan.column_sums;
    const bool kept32 = plan.column_sums == "float32", kept16 = plan.column_sums == "bfloat16";
    const ViewSubset views = all_views(scene.n_angles());
    const size_t plane = size_t(scene.volume.shape[0] * scene.volume.shape[1]), stack = b.data.size();
    // A's rays through this process's planes (a volume, or its planes slab
    // by slab), summed with the others' where the volume is split.
    auto forward_pass = [&](const auto &volume, float *projections, const SlabSettings &in) {
        forward_in_slabs(forward, scene, volume, views, projections, in);
        if (split) split->sum(projections, stack);
    };
    // Each pass's pipelines in a share of what the sums leave
    // (pipeline_share says why); planned so, each update slab is one slab of
    // its own in backward_in_slabs.
    SlabSettings one_slab = settings, forward_settings = settings;
    one_slab.memory_bytes = forward_settings.memory_bytes = pipeline_share(plan.slab_bytes);
    one_slab.planes = 0;
    one_slab.progress = nullptr;
    const size_t largest_slab = size_t(slabs.front().nz) * plane;

    // Row sums A 1 (the interior's ones, a slab's planes at a time), inverted.
    std::vector<float> inverse_row_sums(stack);
    {
        // (The forward pass plans slabs of its own, the largest first.)
        std::vector<float> ones;
        auto planes_of_ones = [&](const ZSlab &slab) {
            ones.resize(std::max(ones.size(), size_t(slab.nz) * plane), 1.0f);
            return ones.data();
        };
        pass("row sums (a forward projection of ones)");
        forward_pass(SlabPlanes(planes_of_ones), inverse_row_sums.data(), forward_settings);
    }
    detail::invert_sums(inverse_row_sums);
    // The column sums, kept where they fit, and their largest, for the dust
    // floor (inverted on use, once the floor is known).
    const std::vector<float> ones_stack(stack, 1.0f);
    std::vector<float> correction(largest_slab), sums(largest_slab);
    std::vector<float> sums32(kept32 ? size_t(scene.volume.voxels()) : 0);
    std::vector<uint16_t> sums16(kept16 ? size_t(scene.volume.voxels()) : 0);
    float largest = 0.0f;
    pass("column sums (a backprojection of ones)" +
         (kept32 || kept16 ? ", kept as " + plan.column_sums : std::string()));
    for (size_t s = 0; s < slabs.size(); s++) {
        const ZSlab &slab = slabs[s];
        float *out = kept32 ? sums32.data() + size_t(slab.z0) * plane : sums.data();
        backward_in_slabs(backward, slab_scene(scene, slab), ones_stack.data(), views, out, one_slab);
        const int64_t n = slab.nz * int64_t(plane);
        largest = std::max(largest, detail::largest_finite(out, n));
        if (kept16)
            detail::parallel_for(n, [&](int64_t begin, int64_t end) {
                for (int64_t i = begin; i < end; i++)
                    sums16[size_t(slab.z0) * plane + size_t(i)] = detail::to_bfloat16(out[i]);
            });
        if (settings.progress) settings.progress(s + 1, slabs.size(), slab);
    }
    if (split) largest = split->largest(largest);
    const float floor = largest * detail::kDustFraction;
    result.setup_seconds = clock.seconds();

    std::vector<float> projected(stack);
    const float lambda = float(o.relaxation);
    for (int it = 1; it <= o.iterations; it++) {
        pass("iteration " + std::to_string(it) + ": forward projection");
        const detail::Clock forward_clock;
        forward_pass(x, projected.data(), forward_settings);
        result.forward_seconds += forward_clock.seconds();
        const double sweep =
            detail::weigh_residual_parallel(b.data.data(), projected.data(), inverse_row_sums.data(), int64_t(stack));
        pass("iteration " + std::to_string(it) + ": backprojections and update");
        for (size_t s = 0; s < slabs.size(); s++) {
            const Scene slab = slab_scene(scene, slabs[s]);
            const detail::Clock backward_clock;
            backward_in_slabs(backward, slab, projected.data(), views, correction.data(), one_slab);
            result.backward_seconds += backward_clock.seconds();
            if (!kept32 && !kept16) {
                const detail::Clock sums_clock;
                backward_in_slabs(backward, slab, ones_stack.data(), views, sums.data(), one_slab);
                result.column_sums_seconds += sums_clock.seconds();
            }
            const size_t at = size_t(slabs[s].z0) * plane;
            float *xs = x + at;
            detail::parallel_for(slabs[s].nz * int64_t(plane), [&](int64_t begin, int64_t end) {
                float *c = sums.data() + begin;
                const float *sum = kept32 ? sums32.data() + at + size_t(begin) : c;
                if (kept16) detail::widen_bfloat16(sums16.data() + at + size_t(begin), end - begin, c);
                detail::invert_above(sum, end - begin, floor, c);
                detail::relaxed_update(xs + begin, c, correction.data() + begin, end - begin, lambda, o.nonnegative);
            });
            if (settings.progress) settings.progress(s + 1, slabs.size(), slabs[s]);
        }
        result.iteration_seconds = clock.seconds() - result.setup_seconds;
        double residual = std::sqrt(sweep);
        if (o.exact_residual) {
            pass("iteration " + std::to_string(it) + ": exact residual");
            forward_pass(x, projected.data(), forward_settings);
            residual = std::sqrt(detail::parallel_sum(int64_t(stack), [&](int64_t i) {
                const double d = double(b.data[size_t(i)]) - double(projected[size_t(i)]);
                return d * d;
            }));
        }
        if (detail::record(result, o, it, residual, clock)) break;
    }
    return result;
}

}  // namespace gjp
