// The linear-operator pair and the iterative methods (SIRT, OS-SART, CGLS).
#include "gjp/reconstruction.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include <unistd.h>

#include "gjp/backward.h"
#include "gjp/error.h"
#include "gjp/forward.h"
#include "gjp/scene_analysis.h"
#include "gjp/voxel_driven.h"
#include "parallel_for.h"
#include "volume_copy.h"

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
    : scene_(scene), axes_(pipeline_axes(scene)), forward_(&forward), backward_(&backward) {
    if (forward.direction != "forward") throw Error("variant " + forward.name + " is not a forward projector");
    if (backward.direction != "backward") throw Error("variant " + backward.name + " is not a backprojector");
    check_variant_fits(forward, scene);
    check_backprojector_fits(backward, scene);
}

Volume LinearOperator::from_native(const std::vector<float> &voxels) const {
    Volume v(volume_shape());
    if (voxels.size() != v.data.size()) throw Error("a native volume of the wrong size");
    v.data = voxels;
    return v;
}

std::vector<float> ProjectorPair::to_native(const Volume &volume) const {
    if (volume.shape != volume_shape() || int64_t(volume.data.size()) != volume.voxels())
        throw Error("the volume's shape does not match the scene's");
    std::vector<float> voxels(volume.data.size());
    detail::copy_voxels(volume.shape, detail::addressing_of(volume),
                        detail::addressing_of_pipeline_order(voxels, volume.shape, axes_));
    return voxels;
}

Volume ProjectorPair::from_native(const std::vector<float> &voxels) const {
    Volume v(volume_shape());
    if (voxels.size() != v.data.size()) throw Error("a native volume of the wrong size");
    detail::copy_voxels(v.shape, detail::addressing_of_pipeline_order(voxels, v.shape, axes_),
                        detail::addressing_of(v));
    return v;
}

Projections ProjectorPair::forward_native(const std::vector<float> &voxels, const ViewSubset &views) const {
    if (!resident_forward_)
        resident_forward_ = std::make_shared<ForwardProjector>(*forward_, scene_, Volume(volume_shape(), 0.0f), axes_);
    resident_forward_->set_volume_z_fastest(voxels);
    resident_forward_->set_views(restrict_views(scene_, views));
    resident_forward_->run();
    return resident_forward_->result();
}

std::vector<float> ProjectorPair::backward_native(const Projections &projections, const ViewSubset &views) const {
    if (backward_->model == "voxel-driven") return to_native(backward(projections, views));
    BackProjector b(*backward_, restrict_views(scene_, views), projections, axes_);
    b.run();
    return b.take_result_z_fastest();
}

bool ProjectorPair::matched() const {
    return backward_->model == forward_->model;
}

Projections ProjectorPair::forward(const Volume &volume, const ViewSubset &views) const {
    ForwardProjector f(*forward_, restrict_views(scene_, views), volume, axes_);
    f.run();
    return f.result();
}

Volume ProjectorPair::backward(const Projections &projections, const ViewSubset &views) const {
    const Scene subset = restrict_views(scene_, views);
    if (backward_->model == "voxel-driven") {
        VoxelDrivenBackprojector b(*backward_, subset, projections);
        b.run();
        return b.result();
    }
    BackProjector b(*backward_, subset, projections, axes_);
    b.run();
    return b.result();
}

const Variant &default_backprojector(const std::string &model, const Scene &scene, const std::string &backend) {
    if (const Variant *v = widest_generic(builtin_backprojectors(), model, scene.beam, backend))
        return fastest_form(builtin_backprojectors(), *v, scene);
    return find_backprojector("voxel-driven", scene.beam, backend);
}

// ---- helpers on flat arrays ----------------------------------------------

namespace {

double norm2(const std::vector<float> &a) {
    return detail::parallel_sum(int64_t(a.size()),
                                [&](int64_t i) { return double(a[size_t(i)]) * double(a[size_t(i)]); });
}

// 1 / s where s > 0 (and finite), else 0: a ray that misses the volume or a
// voxel that no ray reaches gets no update, not a division by zero.
void invert_sums(std::vector<float> &s) {
    // Sums below this fraction of the largest are numerical dust (a ray
    // grazing a corner), whose inverse would blow the update up.
    const float largest = detail::parallel_reduce(
        int64_t(s.size()), 0.0f, [&](int64_t i) { return std::isfinite(s[size_t(i)]) ? s[size_t(i)] : 0.0f; },
        [](float a, float b) { return std::max(a, b); });
    const float floor = largest * 1e-6f;
    detail::parallel_for(int64_t(s.size()), [&](int64_t begin, int64_t end) {
        for (int64_t i = begin; i < end; i++)
            s[size_t(i)] = (std::isfinite(s[size_t(i)]) && s[size_t(i)] > floor) ? 1.0f / s[size_t(i)] : 0.0f;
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

// r = b - A x over the views of b (all of them); x in the operator's order.
Projections residual_of(const LinearOperator &op, const Projections &b, const std::vector<float> &x) {
    Projections r = op.forward_native(x, all_views(op.n_angles()));
    detail::parallel_for(int64_t(r.data.size()), [&](int64_t begin, int64_t end) {
        for (int64_t i = begin; i < end; i++) r.data[size_t(i)] = b.data[size_t(i)] - r.data[size_t(i)];
    });
    return r;
}

// One SIRT-type update on the views of a subset:
// x += lambda C (B (R (b_S - A_S x))), with R and C the inverted sums.
void sirt_update(const LinearOperator &op, const Projections &b_subset, const ViewSubset &views,
                 const std::vector<float> &inverse_row_sums, const std::vector<float> &inverse_col_sums,
                 const IterativeOptions &o, std::vector<float> &x) {
    Projections r = op.forward_native(x, views);
    detail::parallel_for(int64_t(r.data.size()), [&](int64_t begin, int64_t end) {
        for (size_t i = size_t(begin); i < size_t(end); i++)
            r.data[i] = (b_subset.data[i] - r.data[i]) * inverse_row_sums[i];
    });
    const std::vector<float> correction = op.backward_native(r, views);
    const float lambda = float(o.relaxation);
    detail::parallel_for(int64_t(x.size()), [&](int64_t begin, int64_t end) {
        for (size_t i = size_t(begin); i < size_t(end); i++) {
            float v = x[i] + lambda * inverse_col_sums[i] * correction[i];
            if (o.nonnegative && v < 0.0f) v = 0.0f;
            x[i] = v;
        }
    });
}

// The inverted column sums 1 / (B_S 1_S) of every subset. SART on S256
// has 360 of them, 24 GB in float32. Past the budget in float32 they are
// kept in bfloat16 (float32's exponent, 8 bits of mantissa: within 0.2%;
// they scale each voxel's step, and SART's fixed point does not depend on
// them), and past it in 16 bits too they are recomputed on every visit: a
// second backprojection per update, twice the cost.
class InverseColumnSums {
public:
    InverseColumnSums(const LinearOperator &op, const std::vector<ViewSubset> &subsets, double budget_bytes)
        : op_(op), subsets_(subsets) {
        if (budget_bytes <= 0.0) budget_bytes = half_the_memory();
        const double voxels = double(op.volume_shape()[0]) * double(op.volume_shape()[1]) *
                              double(op.volume_shape()[2]) * double(subsets.size());
        storage_ = 4.0 * voxels <= budget_bytes ? "float32" : 2.0 * voxels <= budget_bytes ? "bfloat16" : "recomputed";
        if (storage_ == "float32")
            for (size_t s = 0; s < subsets.size(); s++) float32_.push_back(compute(s));
        if (storage_ == "bfloat16")
            for (size_t s = 0; s < subsets.size(); s++) bfloat16_.push_back(to_bfloat16(compute(s)));
    }
    const std::string &storage() const { return storage_; }
    // Subset s's sums; the reference holds until the next call.
    const std::vector<float> &of(size_t s) {
        if (storage_ == "float32") return float32_[s];
        if (storage_ == "bfloat16") {
            const std::vector<uint16_t> &h = bfloat16_[s];
            scratch_.resize(h.size());
            detail::parallel_for(int64_t(h.size()), [&](int64_t begin, int64_t end) {
                for (size_t i = size_t(begin); i < size_t(end); i++) {
                    const uint32_t bits = uint32_t(h[i]) << 16;
                    std::memcpy(&scratch_[i], &bits, sizeof bits);
                }
            });
            return scratch_;
        }
        scratch_ = compute(s);
        return scratch_;
    }

private:
    std::vector<float> compute(size_t s) const {
        const ViewSubset &views = subsets_[s];
        std::vector<float> c =
            op_.backward_native(Projections(int64_t(views.size()), op_.rows(), op_.cols(), 1.0f), views);
        invert_sums(c);
        return c;
    }
    // Rounded to nearest, ties to even (the sums are finite and >= 0).
    static std::vector<uint16_t> to_bfloat16(const std::vector<float> &f) {
        std::vector<uint16_t> h(f.size());
        detail::parallel_for(int64_t(f.size()), [&](int64_t begin, int64_t end) {
            for (size_t i = size_t(begin); i < size_t(end); i++) {
                uint32_t bits;
                std::memcpy(&bits, &f[i], sizeof bits);
                bits += 0x7fffu + ((bits >> 16) & 1u);
                h[i] = uint16_t(bits >> 16);
            }
        });
        return h;
    }
    static double half_the_memory() {
        const long pages = sysconf(_SC_PHYS_PAGES), page = sysconf(_SC_PAGE_SIZE);
        return pages > 0 && page > 0 ? 0.5 * double(pages) * double(page) : 4.0 * double(1 << 30);
    }
    const LinearOperator &op_;
    const std::vector<ViewSubset> &subsets_;
    std::string storage_;
    std::vector<std::vector<float>> float32_;
    std::vector<std::vector<uint16_t>> bfloat16_;
    std::vector<float> scratch_;
};

}  // namespace

IterativeResult sirt(const LinearOperator &op, const Projections &b, const IterativeOptions &o, const Volume &initial) {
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
    std::vector<float> x = op.to_native(starting_volume(op, initial));
    // Row sums do not depend on the subset: A 1 once for all views.
    std::vector<float> inverse_row_sums = op.forward(Volume(op.volume_shape(), 1.0f)).data;
    invert_sums(inverse_row_sums);
    // (Column sums in the operator's voxel order, as x.)
    InverseColumnSums inverse_col_sums(op, subsets, o.column_sums_budget_bytes);
    result.column_sums = inverse_col_sums.storage();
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
            sirt_update(op, b_subsets[s], subsets[s], r_subsets[s].data, inverse_col_sums.of(s), o, x);
        }
        const double residual = std::sqrt(norm2(residual_of(op, b, x).data));
        if (record(result, o, it, residual, clock)) break;
    }
    result.volume = op.from_native(x);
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
    // Volumes in the operator's voxel order.
    std::vector<float> x = op.to_native(starting_volume(op, initial));
    const ViewSubset views = all_views(op.n_angles());
    Projections r = residual_of(op, b, x);
    std::vector<float> s = op.backward_native(r, views);
    std::vector<float> p = s;
    double gamma = norm2(s);
    for (int it = 1; it <= o.iterations; it++) {
        if (gamma == 0.0) break;  // x solves the normal equations
        const Projections q = op.forward_native(p, views);
        const double qq = norm2(q.data);
        if (!(qq > 0.0)) break;  // p in A's null space: no further progress
        const float alpha = float(gamma / qq);
        detail::parallel_for(int64_t(x.size()), [&](int64_t begin, int64_t end) {
            for (size_t i = size_t(begin); i < size_t(end); i++) x[i] += alpha * p[i];
        });
        detail::parallel_for(int64_t(r.data.size()), [&](int64_t begin, int64_t end) {
            for (size_t i = size_t(begin); i < size_t(end); i++) r.data[i] -= alpha * q.data[i];
        });
        s = op.backward_native(r, views);
        const double gamma_next = norm2(s);
        const float beta = float(gamma_next / gamma);
        gamma = gamma_next;
        detail::parallel_for(int64_t(p.size()), [&](int64_t begin, int64_t end) {
            for (size_t i = size_t(begin); i < size_t(end); i++) p[i] = s[i] + beta * p[i];
        });
        if (record(result, o, it, std::sqrt(norm2(r.data)), clock)) break;
    }
    result.volume = op.from_native(x);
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
