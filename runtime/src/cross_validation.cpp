#include "gjp/cross_validation.h"

#include <cmath>
#include <cstdio>
#include <limits>

#include "gjp/error.h"

namespace gjp {

Agreement compare(const Projections &reference, const Projections &test, double tolerance) {
    if (reference.n_angles != test.n_angles || reference.rows != test.rows || reference.cols != test.cols)
        throw Error("cannot compare projection stacks of different shapes");
    Agreement a;
    a.tolerance = tolerance;
    double diff2 = 0.0, ref2 = 0.0;
    bool finite = true;
    for (size_t k = 0; k < reference.data.size(); k++) {
        const double r = reference.data[k], t = test.data[k], e = std::abs(t - r);
        if (!std::isfinite(r) || !std::isfinite(t)) finite = false;
        diff2 += (t - r) * (t - r);
        ref2 += r * r;
        if (e > a.max_abs) {
            a.max_abs = e;
            const int64_t image = reference.rows * reference.cols;
            a.worst_angle = int64_t(k) / image;
            a.worst_row = (int64_t(k) % image) / reference.cols;
            a.worst_col = int64_t(k) % reference.cols;
        }
    }
    a.rel_l2 = ref2 > 0.0 ? std::sqrt(diff2 / ref2) : std::sqrt(diff2);
    a.pass = finite && a.rel_l2 <= tolerance;
    return a;
}

std::string Agreement::summary() const {
    char text[256];
    std::snprintf(text, sizeof text, "rel l2 %.2e, max abs %.2e at (angle %lld, row %lld, col %lld): %s (tol %.0e)",
                  rel_l2, max_abs, (long long)worst_angle, (long long)worst_row, (long long)worst_col,
                  pass ? "PASS" : "FAIL", tolerance);
    return text;
}

Agreement compare(const Volume &reference, const Volume &test, double tolerance) {
    if (reference.shape != test.shape) throw Error("cannot compare volumes of different shapes");
    // A volume is a stack of z slices of y rows of x values: the projections' layout.
    auto as_stack = [](const Volume &v) {
        Projections p(v.shape[2], v.shape[1], v.shape[0]);
        p.data = v.data;
        return p;
    };
    return compare(as_stack(reference), as_stack(test), tolerance);
}

ProjectionErrors projection_errors(const Projections &reference, const Projections &test) {
    if (reference.n_angles != test.n_angles || reference.rows != test.rows || reference.cols != test.cols)
        throw Error("cannot compare projection stacks of different shapes");
    auto relative = [](double diff2, double ref2) {
        return ref2 > 0.0 ? std::sqrt(diff2 / ref2) : diff2 == 0.0 ? 0.0 : std::numeric_limits<double>::infinity();
    };
    ProjectionErrors e;
    const size_t image = size_t(reference.rows * reference.cols);
    double diff_all = 0.0, ref_all = 0.0;
    for (int64_t k = 0; k < reference.n_angles; k++) {
        double diff2 = 0.0, ref2 = 0.0;
        const float *r = reference.data.data() + size_t(k) * image, *t = test.data.data() + size_t(k) * image;
        for (size_t i = 0; i < image; i++) {
            const double d = double(t[i]) - double(r[i]);
            diff2 += d * d;
            ref2 += double(r[i]) * double(r[i]);
        }
        e.per_projection.push_back(relative(diff2, ref2));
        diff_all += diff2;
        ref_all += ref2;
    }
    e.stack = relative(diff_all, ref_all);
    return e;
}

}  // namespace gjp
