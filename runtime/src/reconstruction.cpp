// The linear-operator pair and the iterative methods (SIRT, OS-SART, CGLS).
#include "gjp/reconstruction.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <memory>

#include <unistd.h>

#include "gjp/backward.h"
#include "gjp/error.h"
#include "gjp/forward.h"
#include "gjp/scene_analysis.h"
#include "parallel_for.h"
#include "volume_copy.h"

namespace gjp {

Scene restrict_views(const Scene &scene, const ViewSubset &views) {
    Scene s = scene;
    s.views.clear();
    for (int64_t k : views) {
        if (k < 0 || k >= scene.n_angles())
            throw Error("view " + std::to_string(k) + " is not in the scene's " + std::to_string(scene.n_angles()) +
                        " views");
        s.views.push_back(scene.views[size_t(k)]);
    }
    return s;
}

std::vector<ViewSubset> ordered_subsets(int64_t n_angles, int64_t n_subsets) {
    if (n_subsets < 1 || n_subsets > n_angles)
        throw Error("the number of subsets must be between 1 and the number of views (" + std::to_string(n_angles) +
                    "), got " + std::to_string(n_subsets));
    // Bit-reversed order of the subset index: consecutive subsets far apart in angle.
    int bits = 0;
    while ((int64_t(1) << bits) < n_subsets) bits++;
    std::vector<int64_t> order;
    for (int64_t i = 0; i < (int64_t(1) << bits); i++) {
        int64_t r = 0;
        for (int b = 0; b < bits; b++)
            if (i & (int64_t(1) << b)) r |= int64_t(1) << (bits - 1 - b);
        if (r < n_subsets) order.push_back(r);
    }
    std::vector<ViewSubset> subsets;
    for (int64_t j : order) {
        ViewSubset s;
        for (int64_t k = j; k < n_angles; k += n_subsets) s.push_back(k);
        subsets.push_back(s);
    }
    return subsets;
}

// ---- the variant pair ----------------------------------------------------

ProjectorPair::ProjectorPair(const Scene &scene, const Variant &forward, const Variant &backward)
    : forward_(forward, scene), backward_(backward, scene, forward_.layout().order) {}

void ProjectorPair::forward(const float *native_volume, const ViewSubset &views, float *out) const {
    forward_.forward(native_volume, views, out);
}

void ProjectorPair::backward(const float *projections, const ViewSubset &views, float *native_volume) const {
    backward_.backward(projections, views, native_volume);
}

bool ProjectorPair::matched() const {
    return backward_.variant().model == forward_.variant().model;
}

Projections LinearOperator::forward(const Volume &volume, const ViewSubset &views) const {
    const std::vector<float> native = layout().from_volume(volume);
    Projections out(int64_t(views.size()), rows(), cols());
    forward(native.data(), views, out.data.data());
    return out;
}

Volume LinearOperator::backward(const Projections &projections, const ViewSubset &views) const {
    check_projection_stack(projections, views.size(), rows(), cols());
    std::vector<float> native = layout().zeros();
    backward(projections.data.data(), views, native.data());
    return layout().to_volume(native.data());
}

const Variant &default_backprojector(Model model, const Scene &scene, Backend backend) {
    if (const Variant *v = query_variant({model, scene, backend, Direction::backward})) return *v;
    return find_variant({Model::voxel_driven, scene, backend, Direction::backward});
}

// ---- helpers on flat arrays ----------------------------------------------

namespace {

double norm2(const float *a, size_t n) {
    return detail::parallel_sum(int64_t(n), [&](int64_t i) { return double(a[i]) * double(a[i]); });
}

double norm2(const std::vector<float> &a) {
    return norm2(a.data(), a.size());
}

// 1 / s where s > 0 (and finite), else 0: a ray that misses the volume or a
// voxel that no ray reaches gets no update, not a division by zero.
// Sums below this fraction of the largest are numerical dust (a ray grazing
// a corner), whose inverse would blow the update up.
constexpr float kDustFraction = 1e-6f;

float largest_finite(const float *s, size_t n) {
    return detail::parallel_reduce(
        int64_t(n), 0.0f, [&](int64_t i) { return std::isfinite(s[i]) ? s[i] : 0.0f; },
        [](float a, float b) { return std::max(a, b); });
}

inline float inverted(float s, float floor) {
    return (std::isfinite(s) && s > floor) ? 1.0f / s : 0.0f;
}

void invert_sums(std::vector<float> &s) {
    const float floor = largest_finite(s.data(), s.size()) * kDustFraction;
    detail::parallel_for(int64_t(s.size()), [&](int64_t begin, int64_t end) {
        for (int64_t i = begin; i < end; i++) s[size_t(i)] = inverted(s[size_t(i)], floor);
    });
}

void check_measurements(const LinearOperator &op, const Projections &b) {
    if (b.n_angles != op.n_angles() || b.rows != op.rows() || b.cols != op.cols())
        throw Error("measured projections of " + std::to_string(b.n_angles) + "x" + std::to_string(b.rows) + "x" +
                    std::to_string(b.cols) + " do not match the scene's " + std::to_string(op.n_angles()) + "x" +
                    std::to_string(op.rows()) + "x" + std::to_string(op.cols()) + " (projections x rows x cols)");
    for (float v : b.data)
        if (!std::isfinite(v)) throw Error("the measured projections hold NaN or Inf");
}

void check_options(const IterativeOptions &o) {
    if (o.iterations < 0) throw Error("the number of iterations must be >= 0");
    if (!std::isfinite(o.relaxation) || o.relaxation <= 0.0 || o.relaxation >= 2.0)
        throw Error("the relaxation must lie in (0, 2), got " + std::to_string(o.relaxation));
    if (!std::isfinite(o.time_limit_s) || o.time_limit_s < 0.0) throw Error("the time limit must be >= 0 seconds");
}

// The starting volume, native.
std::vector<float> starting_volume(const LinearOperator &op, const Volume &initial) {
    if (initial.shape == op.volume_shape() && int64_t(initial.data.size()) == initial.voxels()) {
        for (float v : initial.data)
            if (!std::isfinite(v)) throw Error("the initial volume holds NaN or Inf");
        return op.layout().from_volume(initial);
    }
    if (initial.voxels() != 0) throw Error("the initial volume's shape does not match the scene's");
    return op.layout().zeros();
}

// The measurements of some views, in the subset's order.
Projections gather_views(const Projections &b, const ViewSubset &views) {
    Projections out(int64_t(views.size()), b.rows, b.cols);
    const size_t image = size_t(b.rows * b.cols);
    for (size_t i = 0; i < views.size(); i++)
        std::copy_n(b.data.begin() + std::ptrdiff_t(size_t(views[i]) * image), image,
                    out.data.begin() + std::ptrdiff_t(i * image));
    return out;
}

struct Clock {
    std::chrono::steady_clock::time_point start = std::chrono::steady_clock::now();
    double seconds() const { return std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(); }
};

// Records an iteration; true when the run should stop for time.
bool record(IterativeResult &result, const IterativeOptions &o, int iteration, double residual, const Clock &clock) {
    IterationReport r{iteration, residual, clock.seconds()};
    result.history.push_back(r);
    if (o.progress) o.progress(r);
    if (o.time_limit_s > 0.0 && r.seconds >= o.time_limit_s) {
        result.stopped_by_time_limit = true;
        return true;
    }
    return false;
}

// r = b - A x over all views; x native.
Projections residual_of(const LinearOperator &op, const Projections &b, const std::vector<float> &x) {
    Projections r(op.n_angles(), op.rows(), op.cols());
    op.forward(x.data(), all_views(op.n_angles()), r.data.data());
    detail::parallel_for(int64_t(r.data.size()), [&](int64_t begin, int64_t end) {
        for (int64_t i = begin; i < end; i++) r.data[size_t(i)] = b.data[size_t(i)] - r.data[size_t(i)];
    });
    return r;
}

// The inverted column sums 1 / (B_S 1_S) of every subset, over the interior
// (dense, z fastest along the pipelines' axes). SART on S256 has 360 of
// them, 24 GB in float32. Past the budget in float32 they are kept in
// bfloat16 (float32's exponent, 8 bits of mantissa: within 0.2%; they scale
// each voxel's step, and SART's fixed point does not depend on them), and
// past it in 16 bits too they are recomputed on every visit: a second
// backprojection per update.
class InverseColumnSums {
public:
    // iterations: how often each subset's sums are used. For one or two
    // sweeps, storing them costs more than remaking them (S128, 360 views:
    // the 3 GB take 16 s to compute and first touch, a backprojection of ones
    // per update 6.5 s per sweep), so they are recomputed.
    InverseColumnSums(const LinearOperator &op, const std::vector<ViewSubset> &subsets, double budget_bytes,
                      int iterations)
        : op_(op),
          subsets_(subsets),
          voxels_(size_t(op.layout().shape[0] * op.layout().shape[1] * op.layout().shape[2])) {
        if (budget_bytes <= 0.0) budget_bytes = half_the_memory();
        const double all = double(voxels_) * double(subsets.size());
        storage_ = 4.0 * all <= budget_bytes ? "float32" : 2.0 * all <= budget_bytes ? "bfloat16" : "recomputed";
        if (subsets.size() > 1 && iterations <= 2) storage_ = "recomputed";
        size_t largest = 0;
        for (const ViewSubset &v : subsets) largest = std::max(largest, v.size());
        ones_.assign(largest * size_t(op.rows() * op.cols()), 1.0f);
        sums_ = op.layout().zeros();
        if (storage_ == "float32") {
            float32_.resize(subsets.size());
            for (size_t s = 0; s < subsets.size(); s++) {
                float32_[s].reset(new float[voxels_]);  // (not zeroed: every value is stored below)
                float *out = float32_[s].get();
                compute(s, [&](size_t d, float v) { out[d] = v; });
            }
        } else if (storage_ == "bfloat16") {
            bfloat16_.resize(subsets.size());
            for (size_t s = 0; s < subsets.size(); s++) {
                bfloat16_[s].reset(new uint16_t[voxels_]);
                uint16_t *out = bfloat16_[s].get();
                compute(s, [&](size_t d, float v) { out[d] = to_bfloat16(v); });
            }
        }
        if (storage_ != "recomputed") ones_ = sums_ = std::vector<float>();
    }
    const std::string &storage() const { return storage_; }
    // Seconds spent in the backprojections that recompute the sums.
    double recompute_seconds() const { return recompute_seconds_; }

    // Calls f(native, n, c) per z line (or part of one) of the interior,
    // with c the inverse sums of subset s there (n values), on the thread pool.
    template <class F>
    void for_each_line(size_t s, const F &f) {
        if (storage_ == "float32") {
            const float *c = float32_[s].get();
            op_.layout().for_each_line([&](size_t native, size_t dense, int64_t n) { f(native, n, c + dense); });
            return;
        }
        float floor = 0.0f;
        if (storage_ == "recomputed") {
            const auto t0 = std::chrono::steady_clock::now();
            op_.backward(ones_.data(), subsets_[s], sums_.data());
            recompute_seconds_ += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
            floor = largest_finite(sums_.data(), sums_.size()) * kDustFraction;
        }
        const uint16_t *h = storage_ == "bfloat16" ? bfloat16_[s].get() : nullptr;
        op_.layout().for_each_line([&](size_t native, size_t dense, int64_t n) {
            float c[256];
            for (int64_t z0 = 0; z0 < n; z0 += 256) {
                const int64_t m = std::min<int64_t>(256, n - z0);
                if (h) {
                    for (int64_t i = 0; i < m; i++) {
                        const uint32_t bits = uint32_t(h[dense + size_t(z0 + i)]) << 16;
                        std::memcpy(&c[i], &bits, sizeof bits);
                    }
                } else {
                    for (int64_t i = 0; i < m; i++) c[i] = inverted(sums_[native + size_t(z0 + i)], floor);
                }
                f(native + size_t(z0), m, c);
            }
        });
    }

private:
    // B_S 1 of subset s, inverted, handed voxel by voxel (dense index).
    template <class Store>
    void compute(size_t s, const Store &store) {
        const ViewSubset &views = subsets_[s];
        op_.backward(ones_.data(), views, sums_.data());
        const NativeLayout &layout = op_.layout();
        const float floor = largest_finite(sums_.data(), sums_.size()) * kDustFraction;
        layout.for_each_line([&](size_t native, size_t dense, int64_t n) {
            for (int64_t i = 0; i < n; i++) store(dense + size_t(i), inverted(sums_[native + size_t(i)], floor));
        });
    }
    // Rounded to nearest, ties to even (the sums are finite and >= 0).
    static uint16_t to_bfloat16(float f) {
        uint32_t bits;
        std::memcpy(&bits, &f, sizeof bits);
        bits += 0x7fffu + ((bits >> 16) & 1u);
        return uint16_t(bits >> 16);
    }
    static double half_the_memory() {
        const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
        return pages > 0 && page > 0 ? 0.5 * double(pages) * double(page) : 4.0 * double(1 << 30);
    }
    const LinearOperator &op_;
    const std::vector<ViewSubset> &subsets_;
    size_t voxels_;
    std::string storage_;
    double recompute_seconds_ = 0.0;
    std::vector<float> ones_, sums_;  // a subset of ones; B_S 1, native
    std::vector<std::unique_ptr<float[]>> float32_;
    std::vector<std::unique_ptr<uint16_t[]>> bfloat16_;
};

}  // namespace

IterativeResult sirt(const LinearOperator &op, const Projections &b, const IterativeOptions &o, const Volume &initial) {
    IterativeOptions whole = o;
    whole.subsets = 1;
    return os_sart(op, b, whole, initial);
}

// Each update: r = R (b_S - A_S x) (its norm before R is the subset's
// residual), c = B_S r, x = clamp(x + lambda C c) in one pass over the
// volume. The volume, the correction and the projections stay in buffers
// made once; the plans wrap them.
IterativeResult os_sart(const LinearOperator &op, const Projections &b, const IterativeOptions &o,
                        const Volume &initial) {
    check_measurements(op, b);
    check_options(o);
    const std::vector<ViewSubset> subsets = ordered_subsets(op.n_angles(), o.subsets);
    const Clock clock;
    IterativeResult result;
    std::vector<float> x = starting_volume(op, initial);
    const size_t image = size_t(op.rows() * op.cols());
    // Row sums do not depend on the subset: A 1 once for all views.
    std::vector<float> inverse_row_sums(size_t(op.n_angles()) * image);
    {
        std::vector<float> ones = op.layout().zeros();
        op.layout().for_each_line(
            [&](size_t native, size_t, int64_t n) { std::fill_n(ones.data() + native, size_t(n), 1.0f); });
        op.forward(ones.data(), all_views(op.n_angles()), inverse_row_sums.data());
    }
    invert_sums(inverse_row_sums);
    InverseColumnSums inverse_col_sums(op, subsets, o.column_sums_budget_bytes, o.iterations);
    result.column_sums = inverse_col_sums.storage();
    // Each subset's measurements and inverse row sums, side by side.
    std::vector<Projections> b_subsets, r_subsets;
    size_t largest = 0;
    for (const ViewSubset &views : subsets) {
        b_subsets.push_back(gather_views(b, views));
        Projections r(int64_t(views.size()), op.rows(), op.cols());
        for (size_t i = 0; i < views.size(); i++)
            std::copy_n(inverse_row_sums.begin() + std::ptrdiff_t(size_t(views[i]) * image), image,
                        r.data.begin() + std::ptrdiff_t(i * image));
        r_subsets.push_back(std::move(r));
        largest = std::max(largest, views.size());
    }
    inverse_row_sums = std::vector<float>();
    std::vector<float> projected(largest * image), correction = op.layout().zeros();
    const float lambda = float(o.relaxation);
    const bool nonnegative = o.nonnegative;
    result.setup_seconds = clock.seconds();
    for (int it = 1; it <= o.iterations; it++) {
        double sweep = 0.0;
        for (size_t s = 0; s < subsets.size(); s++) {
            const ViewSubset &views = subsets[s];
            const size_t n = views.size() * image;
            const Clock forward_clock;
            op.forward(x.data(), views, projected.data());
            result.forward_seconds += forward_clock.seconds();
            const float *bs = b_subsets[s].data.data(), *rs = r_subsets[s].data.data();
            sweep += detail::parallel_reduce(
                int64_t(n), 0.0,
                [&](int64_t i) {
                    const float d = bs[i] - projected[size_t(i)];
                    projected[size_t(i)] = d * rs[i];
                    return double(d) * double(d);
                },
                [](double a, double c) { return a + c; });
            const Clock backward_clock;
            op.backward(projected.data(), views, correction.data());
            result.backward_seconds += backward_clock.seconds();
            inverse_col_sums.for_each_line(s, [&](size_t native, int64_t m, const float *c) {
                float *xl = x.data() + native;
                const float *cl = correction.data() + native;
                for (int64_t i = 0; i < m; i++) {
                    float v = xl[i] + lambda * c[i] * cl[i];
                    if (nonnegative) v = std::max(v, 0.0f);
                    xl[i] = v;
                }
            });
        }
        result.iteration_seconds = clock.seconds() - result.setup_seconds;
        result.column_sums_seconds = inverse_col_sums.recompute_seconds();
        const double residual = o.exact_residual ? std::sqrt(norm2(residual_of(op, b, x).data)) : std::sqrt(sweep);
        if (record(result, o, it, residual, clock)) break;
    }
    result.volume = op.layout().to_volume(x.data());
    return result;
}

IterativeResult cgls(const LinearOperator &op, const Projections &b, const IterativeOptions &o, const Volume &initial) {
    check_measurements(op, b);
    check_options(o);
    if (!op.matched())
        throw Error(
            "CGLS needs a matched projector pair (the backprojector the transpose of the forward "
            "projector); this backprojector is not");
    const Clock clock;
    IterativeResult result;
    // Volumes native (their borders stay zero: only interiors are written,
    // so sums over whole native arrays are sums over the volume).
    std::vector<float> x = starting_volume(op, initial);
    const ViewSubset views = all_views(op.n_angles());
    Projections r = residual_of(op, b, x);
    std::vector<float> s = op.layout().zeros();
    op.backward(r.data.data(), views, s.data());
    std::vector<float> p = s;
    Projections q(op.n_angles(), op.rows(), op.cols());
    double gamma = norm2(s);
    for (int it = 1; it <= o.iterations; it++) {
        if (gamma == 0.0) break;  // x solves the normal equations
        op.forward(p.data(), views, q.data.data());
        const double qq = norm2(q.data);
        if (!(qq > 0.0)) break;  // p in A's null space: no further progress
        const float alpha = float(gamma / qq);
        detail::parallel_for(int64_t(x.size()), [&](int64_t begin, int64_t end) {
            for (size_t i = size_t(begin); i < size_t(end); i++) x[i] += alpha * p[i];
        });
        detail::parallel_for(int64_t(r.data.size()), [&](int64_t begin, int64_t end) {
            for (size_t i = size_t(begin); i < size_t(end); i++) r.data[i] -= alpha * q.data[i];
        });
        op.backward(r.data.data(), views, s.data());
        const double gamma_next = norm2(s);
        const float beta = float(gamma_next / gamma);
        gamma = gamma_next;
        detail::parallel_for(int64_t(p.size()), [&](int64_t begin, int64_t end) {
            for (size_t i = size_t(begin); i < size_t(end); i++) p[i] = s[i] + beta * p[i];
        });
        if (record(result, o, it, std::sqrt(norm2(r.data)), clock)) break;
    }
    result.volume = op.layout().to_volume(x.data());
    return result;
}

double relative_l2(const Volume &reference, const Volume &test, const std::vector<uint8_t> &mask) {
    if (reference.shape != test.shape || reference.data.size() != test.data.size())
        throw Error("cannot compare volumes of different shapes");
    if (!mask.empty() && mask.size() != reference.data.size()) throw Error("the mask does not match the volume");
    double num = 0.0, den = 0.0;
    for (size_t i = 0; i < reference.data.size(); i++) {
        if (!mask.empty() && !mask[i]) continue;
        const double d = double(test.data[i]) - double(reference.data[i]);
        num += d * d;
        den += double(reference.data[i]) * double(reference.data[i]);
    }
    if (den == 0.0) throw Error("the reference volume is zero where it is compared");
    return std::sqrt(num / den);
}

}  // namespace gjp
