// CGLS past memory: the iterate x and the directions s and p in the file
// layout (memory-mapped files, say), gone through in z-slabs in every pass,
// with the same arithmetic as cgls() (iterative_methods.cpp) on a one-call
// pair: per iteration a forward pass over p, x += alpha p, a backward pass
// into s, ||s||^2, p = s + beta p. Only the projections (the measurements,
// the residual r and A p) are held whole.
#include <algorithm>
#include <cmath>
#include <functional>
#include <string>
#include <vector>

#include "gjp/error.h"
#include "gjp/reconstruction.h"
#include "gjp/slabs.h"
#include "iteration_steps.h"
#include "parallel_for.h"

namespace gjp {

namespace {

// What one pass's pipeline buffers may take: a quarter, so that the planes
// of the volumes the pass reads or writes (let go after each slab) fit
// beside them.
SlabSettings pass_share(const SlabSettings &settings) {
    SlabSettings share = settings;
    share.memory_bytes = 0.25 * settings.memory_bytes;
    return share;
}

}  // namespace

std::vector<ZSlab> plan_cgls_in_slabs(const Scene &scene, const Variant &forward, const Variant &backward,
                                      const SlabSettings &settings) {
    if (forward.direction != Direction::forward || backward.direction != Direction::backward)
        throw Error("CGLS in slabs takes a forward projector and a backprojector, got " + forward.name + " and " +
                    backward.name);
    if (backward.model != forward.model)
        throw Error(
            "CGLS needs a matched projector pair (the backprojector the transpose of the forward "
            "projector); " +
            backward.name + " is not " + forward.name + "'s");
    const SlabSettings share = pass_share(settings);
    plan_z_slabs(scene, forward, share);
    return plan_z_slabs(scene, backward, share);
}

IterativeResult cgls_in_slabs(const Variant &forward, const Variant &backward, const Scene &scene, const Projections &b,
                              const IterativeOptions &o, const CglsVolumes &v, const SlabSettings &settings,
                              const std::function<void(const std::string &)> &on_pass, const SplitVolume *split) {
    auto pass = [&](const std::string &what) {
        if (on_pass) on_pass(what);
    };
    detail::check_measurements(b, scene.n_angles(), scene.detector.rows, scene.detector.cols);
    detail::check_options(o);
    if (!v.x || !v.s || !v.p) throw Error("CGLS in slabs needs its three volumes (x, s, p)");
    const detail::Clock clock;
    IterativeResult result;
    const ViewSubset views = all_views(scene.n_angles());
    const size_t plane = size_t(scene.volume.shape[0] * scene.volume.shape[1]), stack = b.data.size();
    // The element-wise passes go by the backward pass's slabs: a slab of two
    // volumes at a time, let go after it.
    const std::vector<ZSlab> slabs = plan_cgls_in_slabs(scene, forward, backward, settings);
    const SlabSettings share = pass_share(settings);
    auto let_go = [&](float *array, const ZSlab &slab) {
        if (v.let_go) v.let_go(array, size_t(slab.z0) * plane, size_t(slab.nz) * plane);
    };
    auto releasing = [&](float *array) {
        SlabSettings s = share;
        s.progress = [&, array](size_t done, size_t count, const ZSlab &slab) {
            let_go(array, slab);
            if (settings.progress) settings.progress(done, count, slab);
        };
        return s;
    };
    // A and A^T in slabs; A's rays summed over the processes where the
    // volume is split.
    auto project = [&](float *volume, float *out) {
        const detail::Clock forward_clock;
        forward_in_slabs(forward, scene, volume, views, out, releasing(volume));
        if (split) split->sum(out, stack);
        result.forward_seconds += forward_clock.seconds();
    };
    auto backproject = [&](const float *projections, float *volume) {
        const detail::Clock backward_clock;
        backward_in_slabs(backward, scene, projections, views, volume, releasing(volume));
        result.backward_seconds += backward_clock.seconds();
    };
    // Element-wise over the volumes, slab by slab; returns the sum of
    // term(slab's floats) over all the processes' volumes.
    auto over_slabs = [&](std::initializer_list<float *> arrays, const std::function<double(size_t, int64_t)> &f) {
        double total = 0.0;
        for (const ZSlab &slab : slabs) {
            total += f(size_t(slab.z0) * plane, slab.nz * int64_t(plane));
            for (float *a : arrays) let_go(a, slab);
        }
        return split ? split->total(total) : total;
    };
    auto norm2_of = [&](float *a) {
        return over_slabs({a}, [&](size_t at, int64_t n) {
            return detail::parallel_sum(
                n, [&](int64_t i) { return double(a[at + size_t(i)]) * double(a[at + size_t(i)]); });
        });
    };
    auto axpy = [&](float *y, float alpha, float *a) {  // y += alpha a
        over_slabs({y, a}, [&](size_t at, int64_t n) {
            detail::parallel_for(n, [&](int64_t begin, int64_t end) {
                for (int64_t i = begin; i < end; i++) y[at + size_t(i)] += alpha * a[at + size_t(i)];
            });
            return 0.0;
        });
    };

    // r = b - A x, s = A^T r, p = s, gamma = ||s||^2.
    pass("set-up: the residual and the first direction");
    std::vector<float> r(stack), q(stack);
    project(v.x, r.data());
    detail::parallel_for(int64_t(stack), [&](int64_t begin, int64_t end) {
        for (int64_t i = begin; i < end; i++) r[size_t(i)] = b.data[size_t(i)] - r[size_t(i)];
    });
    backproject(r.data(), v.s);
    over_slabs({v.s, v.p}, [&](size_t at, int64_t n) {
        std::copy_n(v.s + at, size_t(n), v.p + at);
        return 0.0;
    });
    double gamma = norm2_of(v.s);
    result.setup_seconds = clock.seconds();
    result.forward_seconds = result.backward_seconds = 0.0;
    for (int it = 1; it <= o.iterations; it++) {
        if (gamma == 0.0) break;  // x solves the normal equations
        pass("iteration " + std::to_string(it) + ": forward projection");
        project(v.p, q.data());
        const double qq = detail::parallel_sum(int64_t(stack),
                                               [&](int64_t i) { return double(q[size_t(i)]) * double(q[size_t(i)]); });
        if (!(qq > 0.0)) break;  // p in A's null space: no further progress
        const float alpha = float(gamma / qq);
        axpy(v.x, alpha, v.p);
        detail::parallel_for(int64_t(stack), [&](int64_t begin, int64_t end) {
            for (int64_t i = begin; i < end; i++) r[size_t(i)] -= alpha * q[size_t(i)];
        });
        pass("iteration " + std::to_string(it) + ": backprojection and directions");
        backproject(r.data(), v.s);
        const double gamma_next = norm2_of(v.s);
        const float beta = float(gamma_next / gamma);
        gamma = gamma_next;
        over_slabs({v.p, v.s}, [&](size_t at, int64_t n) {
            detail::parallel_for(n, [&](int64_t begin, int64_t end) {
                for (int64_t i = begin; i < end; i++)
                    v.p[at + size_t(i)] = v.s[at + size_t(i)] + beta * v.p[at + size_t(i)];
            });
            return 0.0;
        });
        result.iteration_seconds = clock.seconds() - result.setup_seconds;
        const double rr = detail::parallel_sum(int64_t(stack),
                                               [&](int64_t i) { return double(r[size_t(i)]) * double(r[size_t(i)]); });
        if (detail::record(result, o, it, std::sqrt(rr), clock)) break;
    }
    return result;
}

}  // namespace gjp
