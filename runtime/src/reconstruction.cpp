// The linear-operator pair and the iterative methods (SIRT, OS-SART, CGLS).
#include "gjp/reconstruction.h"

#include <algorithm>
#include <cmath>

#include "gjp/backward.h"
#include "gjp/error.h"
#include "gjp/forward.h"
#include "gjp/voxel_driven.h"
#include "parallel_for.h"

namespace gjp {

ViewSubset all_views(int64_t n_angles) {
    ViewSubset v(size_t(std::max<int64_t>(n_angles, 0)));
    for (int64_t k = 0; k < n_angles; k++) v[size_t(k)] = k;
    return v;
}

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
    : scene_(scene), forward_(&forward), backward_(&backward) {
    if (forward.direction != "forward") throw Error("variant " + forward.name + " is not a forward projector");
    if (backward.direction != "backward") throw Error("variant " + backward.name + " is not a backprojector");
    check_variant_fits(forward, scene);
    check_backprojector_fits(backward, scene);
}

bool ProjectorPair::matched() const { return backward_->model == forward_->model; }

Projections ProjectorPair::forward(const Volume &volume, const ViewSubset &views) const {
    return gjp::forward(volume, restrict_views(scene_, views), *forward_);
}

Volume ProjectorPair::backward(const Projections &projections, const ViewSubset &views) const {
    const Scene subset = restrict_views(scene_, views);
    if (backward_->model == "voxel-driven") {
        VoxelDrivenBackprojector b(*backward_, subset, projections);
        b.run();
        return b.result();
    }
    return gjp::backward(projections, subset, *backward_);
}

const Variant &default_backprojector(const std::string &model, BeamKind beam, const std::string &backend) {
    for (const Variant &v : builtin_backprojectors())
        if (v.model == model && v.beam == beam && v.backend == backend && v.form == "generic") return v;
    return find_backprojector("voxel-driven", beam, backend);
}

// ---- helpers on flat arrays ----------------------------------------------

namespace {

double norm2(const std::vector<float> &a) {
    return detail::parallel_sum(int64_t(a.size()), [&](int64_t i) { return double(a[size_t(i)]) * double(a[size_t(i)]); });
}

// 1 / s where s > 0 (and finite), else 0: a ray that misses the volume or a
// voxel that no ray reaches gets no update, not a division by zero.
void invert_sums(std::vector<float> &s) {
    // Sums below this fraction of the largest are numerical dust (a ray
    // grazing a corner), whose inverse would blow the update up.
    float largest = 0.0f;
    for (float v : s)
        if (std::isfinite(v)) largest = std::max(largest, v);
    const float floor = largest * 1e-6f;
    detail::parallel_for(int64_t(s.size()), [&](int64_t begin, int64_t end) {
        for (int64_t i = begin; i < end; i++) s[size_t(i)] = (std::isfinite(s[size_t(i)]) && s[size_t(i)] > floor) ? 1.0f / s[size_t(i)] : 0.0f;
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

Volume starting_volume(const LinearOperator &op, const Volume &initial) {
    if (initial.shape == op.volume_shape() && int64_t(initial.data.size()) == initial.voxels()) {
        for (float v : initial.data)
            if (!std::isfinite(v)) throw Error("the initial volume holds NaN or Inf");
        return initial;
    }
    if (initial.voxels() != 0) throw Error("the initial volume's shape does not match the scene's");
    return Volume(op.volume_shape(), 0.0f);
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

// r = b - A x over the views of b (all of them).
Projections residual_of(const LinearOperator &op, const Projections &b, const Volume &x) {
    Projections r = op.forward(x);
    detail::parallel_for(int64_t(r.data.size()), [&](int64_t begin, int64_t end) {
        for (int64_t i = begin; i < end; i++) r.data[size_t(i)] = b.data[size_t(i)] - r.data[size_t(i)];
    });
    return r;
}

// One SIRT-type update on the views of a subset:
// x += lambda C (B (R (b_S - A_S x))), with R and C the inverted sums.
void sirt_update(const LinearOperator &op, const Projections &b_subset, const ViewSubset &views,
                 const std::vector<float> &inverse_row_sums, const std::vector<float> &inverse_col_sums,
                 const IterativeOptions &o, Volume &x) {
    Projections r = op.forward(x, views);
    detail::parallel_for(int64_t(r.data.size()), [&](int64_t begin, int64_t end) {
        for (size_t i = size_t(begin); i < size_t(end); i++)
            r.data[i] = (b_subset.data[i] - r.data[i]) * inverse_row_sums[i];
    });
    const Volume correction = op.backward(r, views);
    const float lambda = float(o.relaxation);
    detail::parallel_for(int64_t(x.data.size()), [&](int64_t begin, int64_t end) {
        for (size_t i = size_t(begin); i < size_t(end); i++) {
            float v = x.data[i] + lambda * inverse_col_sums[i] * correction.data[i];
            if (o.nonnegative && v < 0.0f) v = 0.0f;
            x.data[i] = v;
        }
    });
}

}  // namespace

IterativeResult sirt(const LinearOperator &op, const Projections &b, const IterativeOptions &o,
                     const Volume &initial) {
    IterativeOptions whole = o;
    whole.subsets = 1;
    return os_sart(op, b, whole, initial);
}

IterativeResult os_sart(const LinearOperator &op, const Projections &b, const IterativeOptions &o,
                        const Volume &initial) {
    check_measurements(op, b);
    check_options(o);
    const std::vector<ViewSubset> subsets = ordered_subsets(op.n_angles(), o.subsets);
    const Clock clock;
    IterativeResult result;
    result.volume = starting_volume(op, initial);
    Volume &x = result.volume;
    // Row sums do not depend on the subset: A 1 once for all views.
    std::vector<float> inverse_row_sums = op.forward(Volume(op.volume_shape(), 1.0f)).data;
    invert_sums(inverse_row_sums);
    // Column sums per subset, B_S 1_S: kept while they fit in 4 GiB, else
    // recomputed on each visit (SART on large scenes).
    const double col_sum_bytes = 4.0 * double(x.voxels()) * double(subsets.size());
    const bool keep_col_sums = col_sum_bytes <= 4.0 * double(1 << 30);
    std::vector<std::vector<float>> kept;
    auto col_sums = [&](size_t s) {
        const ViewSubset &views = subsets[s];
        std::vector<float> c = op.backward(Projections(int64_t(views.size()), op.rows(), op.cols(), 1.0f), views).data;
        invert_sums(c);
        return c;
    };
    if (keep_col_sums)
        for (size_t s = 0; s < subsets.size(); s++) kept.push_back(col_sums(s));
    std::vector<Projections> b_subsets, r_subsets;
    for (const ViewSubset &views : subsets) {
        b_subsets.push_back(gather_views(b, views));
        Projections r(int64_t(views.size()), op.rows(), op.cols());
        const size_t image = size_t(op.rows() * op.cols());
        for (size_t i = 0; i < views.size(); i++)
            std::copy_n(inverse_row_sums.begin() + std::ptrdiff_t(size_t(views[i]) * image), image,
                        r.data.begin() + std::ptrdiff_t(i * image));
        r_subsets.push_back(std::move(r));
    }
    for (int it = 1; it <= o.iterations; it++) {
        for (size_t s = 0; s < subsets.size(); s++) {
            if (keep_col_sums) {
                sirt_update(op, b_subsets[s], subsets[s], r_subsets[s].data, kept[s], o, x);
            } else {
                sirt_update(op, b_subsets[s], subsets[s], r_subsets[s].data, col_sums(s), o, x);
            }
        }
        const double residual = std::sqrt(norm2(residual_of(op, b, x).data));
        if (record(result, o, it, residual, clock)) break;
    }
    return result;
}

IterativeResult cgls(const LinearOperator &op, const Projections &b, const IterativeOptions &o,
                     const Volume &initial) {
    check_measurements(op, b);
    check_options(o);
    if (!op.matched())
        throw Error("CGLS needs a matched projector pair (the backprojector the transpose of the forward "
                    "projector); this backprojector is not");
    const Clock clock;
    IterativeResult result;
    result.volume = starting_volume(op, initial);
    Volume &x = result.volume;
    Projections r = residual_of(op, b, x);
    Volume s = op.backward(r);
    Volume p = s;
    double gamma = norm2(s.data);
    for (int it = 1; it <= o.iterations; it++) {
        if (gamma == 0.0) break;  // x solves the normal equations
        const Projections q = op.forward(p);
        const double qq = norm2(q.data);
        if (!(qq > 0.0)) break;   // p in A's null space: no further progress
        const float alpha = float(gamma / qq);
        detail::parallel_for(int64_t(x.data.size()), [&](int64_t begin, int64_t end) {
            for (size_t i = size_t(begin); i < size_t(end); i++) x.data[i] += alpha * p.data[i];
        });
        detail::parallel_for(int64_t(r.data.size()), [&](int64_t begin, int64_t end) {
            for (size_t i = size_t(begin); i < size_t(end); i++) r.data[i] -= alpha * q.data[i];
        });
        s = op.backward(r);
        const double gamma_next = norm2(s.data);
        const float beta = float(gamma_next / gamma);
        gamma = gamma_next;
        detail::parallel_for(int64_t(p.data.size()), [&](int64_t begin, int64_t end) {
            for (size_t i = size_t(begin); i < size_t(end); i++) p.data[i] = s.data[i] + beta * p.data[i];
        });
        if (record(result, o, it, std::sqrt(norm2(r.data)), clock)) break;
    }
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
