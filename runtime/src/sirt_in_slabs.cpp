// SIRT past memory: the iterate in the file layout (a memory-mapped .raw
// file, say), gone through in z-slabs (slabs.h) in every pass.
//
// Each iteration is one forward pass over the slabs (A x, summed into the
// projections) and one update pass: per slab, its part of B R (b - A x) and
// of B 1 (slabs.h: the backprojection into a slab is that slab's part of the
// whole one), then x += lambda C c there. The column sums are remade per
// slab in every iteration, a second backprojection, because a whole volume
// of them would not fit beside the slabs; their largest, for the dust
// floor, is found once at set-up (the CPU transposes are deterministic, so
// every remake gives the same sums).
#include <algorithm>
#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "elementwise.h"
#include "gjp/error.h"
#include "gjp/reconstruction.h"
#include "gjp/slabs.h"
#include "iteration_steps.h"
#include "parallel_for.h"

namespace gjp {

std::vector<ZSlab> sirt_update_slabs(const Scene &scene, const Variant &backward, const SlabSettings &settings) {
    // A slab's correction and column sums (the file layout) are held
    // throughout, in half the room; the other half takes one
    // backprojection's buffers (at least a slab in the pipeline layout) or
    // one forward projection's.
    SlabSettings half = settings;
    half.memory_bytes = 0.5 * settings.memory_bytes;
    return plan_z_slabs(scene, backward, half);
}

IterativeResult sirt_in_slabs(const Variant &forward, const Variant &backward, const Scene &scene, const Projections &b,
                              const IterativeOptions &o, float *x, const SlabSettings &settings,
                              const std::function<void(const std::string &)> &on_pass) {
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
    result.column_sums = "recomputed";
    const ViewSubset views = all_views(scene.n_angles());
    const size_t plane = size_t(scene.volume.shape[0] * scene.volume.shape[1]), stack = b.data.size();
    // Each pass in half the room (sirt_update_slabs says why); planned so,
    // each update slab is one slab of its own in backward_in_slabs.
    const std::vector<ZSlab> slabs = sirt_update_slabs(scene, backward, settings);
    SlabSettings one_slab = settings, forward_settings = settings;
    one_slab.memory_bytes = forward_settings.memory_bytes = 0.5 * settings.memory_bytes;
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
        forward_in_slabs(forward, scene, planes_of_ones, views, inverse_row_sums.data(), forward_settings);
    }
    detail::invert_sums(inverse_row_sums);
    // The largest column sum, for the dust floor.
    const std::vector<float> ones_stack(stack, 1.0f);
    std::vector<float> correction(largest_slab), sums(largest_slab);
    float largest = 0.0f;
    pass("the largest column sum (a backprojection of ones)");
    for (size_t s = 0; s < slabs.size(); s++) {
        const ZSlab &slab = slabs[s];
        backward_in_slabs(backward, slab_scene(scene, slab), ones_stack.data(), views, sums.data(), one_slab);
        largest = std::max(largest, detail::largest_finite(sums.data(), slab.nz * int64_t(plane)));
        if (settings.progress) settings.progress(s + 1, slabs.size(), slab);
    }
    const float floor = largest * detail::kDustFraction;
    result.setup_seconds = clock.seconds();

    std::vector<float> projected(stack);
    const float lambda = float(o.relaxation);
    for (int it = 1; it <= o.iterations; it++) {
        pass("iteration " + std::to_string(it) + ": forward projection");
        const detail::Clock forward_clock;
        forward_in_slabs(forward, scene, x, views, projected.data(), forward_settings);
        result.forward_seconds += forward_clock.seconds();
        const double sweep =
            detail::weigh_residual_parallel(b.data.data(), projected.data(), inverse_row_sums.data(), int64_t(stack));
        pass("iteration " + std::to_string(it) + ": backprojections and update");
        for (size_t s = 0; s < slabs.size(); s++) {
            const Scene slab = slab_scene(scene, slabs[s]);
            const detail::Clock backward_clock;
            backward_in_slabs(backward, slab, projected.data(), views, correction.data(), one_slab);
            result.backward_seconds += backward_clock.seconds();
            const detail::Clock sums_clock;
            backward_in_slabs(backward, slab, ones_stack.data(), views, sums.data(), one_slab);
            result.column_sums_seconds += sums_clock.seconds();
            float *xs = x + size_t(slabs[s].z0) * plane;
            detail::parallel_for(slabs[s].nz * int64_t(plane), [&](int64_t begin, int64_t end) {
                detail::invert_above(sums.data() + begin, end - begin, floor, sums.data() + begin);
                detail::relaxed_update(xs + begin, sums.data() + begin, correction.data() + begin, end - begin, lambda,
                                       o.nonnegative);
            });
            if (settings.progress) settings.progress(s + 1, slabs.size(), slabs[s]);
        }
        result.iteration_seconds = clock.seconds() - result.setup_seconds;
        double residual = std::sqrt(sweep);
        if (o.exact_residual) {
            pass("iteration " + std::to_string(it) + ": exact residual");
            forward_in_slabs(forward, scene, x, views, projected.data(), forward_settings);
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
