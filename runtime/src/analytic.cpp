// Exact line integrals of the modified Shepp-Logan phantom (analytic.h).
//
// Frames: world p (mm) -> normalised n_k = (p_k - offset_k) / h_k with
// h_k = shape_k * spacing_k / 2 (phantom.cpp's mapping) -> rotated q = R n
// (rotation(), as inside() uses it) -> scaled s = ((q0-x0)/a, (q1-y0)/b,
// (q2-z0)/c), where the ellipsoid is |s| <= 1. All three maps are affine, so
// one matrix M = S R H^-1 and one vector c take a world point to s = M p - c,
// and a line a + t r to A + t B with A = M a - c, B = M r: the roots of
// |A + t B|^2 = 1 bound the chord, whose length is (t2 - t1) |r| in mm.
#include <cstddef>  // arrays.h uses size_t without including it

#include "gjp/analytic.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "gjp/error.h"

namespace gjp {

namespace {

using Vec3 = std::array<double, 3>;

double dot(const Vec3 &a, const Vec3 &b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

// The t interval of a + t r inside the unit ball, given A = frame(a) and
// B = frame(r); false when the line misses or only touches it.
inline bool ball_roots(const Vec3 &A, const Vec3 &B, double &t1, double &t2) {
    const double bb = dot(B, B);
    if (!(bb > 0.0)) return false;
    const double ab = dot(A, B), aa = dot(A, A);
    const double disc = ab * ab - bb * (aa - 1.0);
    if (!(disc > 0.0)) return false;
    const double s = std::sqrt(disc);
    t1 = (-ab - s) / bb;
    t2 = (-ab + s) / bb;
    return true;
}

// One ellipsoid mapped to world coordinates (mm) of one grid.
struct WorldEllipsoid {
    double density;
    double m[9];  // s = M p - c
    double c[3];
    WorldEllipsoid(const Ellipsoid &e, const VolumeGrid &grid) : density(e.density) {
        const std::array<double, 9> r = rotation(e);
        const double axis[3] = {e.a, e.b, e.c}, centre[3] = {e.x0, e.y0, e.z0};
        for (int i = 0; i < 3; i++) {
            double ci = centre[i];
            for (int j = 0; j < 3; j++) {
                const double h = 0.5 * double(grid.shape[j]) * grid.spacing[j];
                m[3 * i + j] = r[3 * i + j] / h;
                ci += r[3 * i + j] / h * grid.offset[j];
            }
            for (int j = 0; j < 3; j++) m[3 * i + j] /= axis[i];
            c[i] = ci / axis[i];
        }
    }
    Vec3 point(const Vec3 &p) const {
        return {m[0] * p[0] + m[1] * p[1] + m[2] * p[2] - c[0],
                m[3] * p[0] + m[4] * p[1] + m[5] * p[2] - c[1],
                m[6] * p[0] + m[7] * p[1] + m[8] * p[2] - c[2]};
    }
    Vec3 direction(const Vec3 &r) const {
        return {m[0] * r[0] + m[1] * r[1] + m[2] * r[2], m[3] * r[0] + m[4] * r[1] + m[5] * r[2],
                m[6] * r[0] + m[7] * r[1] + m[8] * r[2]};
    }
};

std::vector<WorldEllipsoid> prepare(const std::vector<Ellipsoid> &ellipsoids, const VolumeGrid &grid) {
    std::vector<WorldEllipsoid> out;
    out.reserve(ellipsoids.size());
    for (const Ellipsoid &e : ellipsoids) out.emplace_back(e, grid);
    return out;
}

// Clips [t_lo, t_hi] to the part of a + t r inside the volume box (slab
// method); false when nothing is left.
bool clip_to_box(const VolumeGrid &grid, const Vec3 &a, const Vec3 &r, double &t_lo, double &t_hi) {
    for (int k = 0; k < 3; k++) {
        const double h = 0.5 * double(grid.shape[k]) * grid.spacing[k];
        const double lo = grid.offset[k] - h, hi = grid.offset[k] + h;
        if (r[k] == 0.0) {
            if (a[k] < lo || a[k] > hi) return false;
            continue;
        }
        double t0 = (lo - a[k]) / r[k], t1 = (hi - a[k]) / r[k];
        if (t0 > t1) std::swap(t0, t1);
        t_lo = std::max(t_lo, t0);
        t_hi = std::min(t_hi, t1);
    }
    return t_hi > t_lo;
}

// Sum of density x (clipped t length) over the ellipsoids, for a line whose
// frame points A_e are precomputed (cone beam: the source, once per view).
inline double integral_t(const std::vector<WorldEllipsoid> &ells, const Vec3 *A, const Vec3 &r,
                         double t_lo, double t_hi) {
    double sum = 0.0;
    for (size_t e = 0; e < ells.size(); e++) {
        double t1, t2;
        if (!ball_roots(A[e], ells[e].direction(r), t1, t2)) continue;
        const double len = std::min(t2, t_hi) - std::max(t1, t_lo);
        if (len > 0.0) sum += ells[e].density * len;
    }
    return sum;
}

double ray_integral(const VolumeGrid &grid, const std::vector<WorldEllipsoid> &ells, const Vec3 &a,
                    const Vec3 &r, bool segment, std::vector<Vec3> &scratch) {
    const double inf = std::numeric_limits<double>::infinity();
    double t_lo = segment ? 0.0 : -inf, t_hi = segment ? 1.0 : inf;
    if (!clip_to_box(grid, a, r, t_lo, t_hi)) return 0.0;
    scratch.resize(ells.size());
    for (size_t e = 0; e < ells.size(); e++) scratch[e] = ells[e].point(a);
    return integral_t(ells, scratch.data(), r, t_lo, t_hi) * std::sqrt(dot(r, r));
}

}  // namespace

double ellipsoid_chord(const Ellipsoid &e, const Vec3 &a, const Vec3 &r, bool segment) {
    const std::array<double, 9> R = rotation(e);
    const double axis[3] = {e.a, e.b, e.c}, centre[3] = {e.x0, e.y0, e.z0};
    Vec3 A{}, B{};
    for (int i = 0; i < 3; i++) {
        A[i] = (R[3 * i] * a[0] + R[3 * i + 1] * a[1] + R[3 * i + 2] * a[2] - centre[i]) / axis[i];
        B[i] = (R[3 * i] * r[0] + R[3 * i + 1] * r[1] + R[3 * i + 2] * r[2]) / axis[i];
    }
    double t1, t2;
    if (!ball_roots(A, B, t1, t2)) return 0.0;
    if (segment) {
        t1 = std::max(t1, 0.0);
        t2 = std::min(t2, 1.0);
    }
    return t2 > t1 ? (t2 - t1) * std::sqrt(dot(r, r)) : 0.0;
}

double analytic_ray_integral(const VolumeGrid &grid, const Vec3 &a_mm, const Vec3 &r_mm, bool segment,
                             const std::vector<Ellipsoid> &ellipsoids) {
    const std::vector<WorldEllipsoid> ells = prepare(ellipsoids, grid);
    std::vector<Vec3> scratch;
    return ray_integral(grid, ells, a_mm, r_mm, segment, scratch);
}

double analytic_ray_integral(const VolumeGrid &grid, const Vec3 &a_mm, const Vec3 &r_mm, bool segment) {
    return analytic_ray_integral(grid, a_mm, r_mm, segment, modified_shepp_logan());
}

Projections analytic_projections(const Scene &scene, int subpixels) {
    if (subpixels < 1)
        throw Error("analytic projections: subpixels must be >= 1, got " + std::to_string(subpixels));
    validate_scene(scene);
    const int K = subpixels;
    const VolumeGrid &grid = scene.volume;
    const std::vector<WorldEllipsoid> ells = prepare(modified_shepp_logan(), grid);
    const int64_t n = scene.n_angles(), rows = scene.detector.rows, cols = scene.detector.cols;
    const bool cone = scene.beam == BeamKind::cone;
    const double inf = std::numeric_limits<double>::infinity();
    std::vector<double> offsets(static_cast<size_t>(K));
    for (int j = 0; j < K; j++) offsets[size_t(j)] = (j + 0.5) / K - 0.5;
    const double inv_rays = 1.0 / (double(K) * double(K));

    Projections out(n, rows, cols);
#pragma omp parallel
    {
        std::vector<Vec3> A(ells.size());
#pragma omp for schedule(dynamic)
        for (int64_t k = 0; k < n; k++) {
            const GeometryRow &g = scene.views[size_t(k)];
            const Vec3 first{g[0], g[1], g[2]}, u{g[6], g[7], g[8]}, v{g[9], g[10], g[11]};
            if (cone)  // every ray of the view starts at the source
                for (size_t e = 0; e < ells.size(); e++) A[e] = ells[e].point(first);
            for (int64_t row = 0; row < rows; row++)
                for (int64_t col = 0; col < cols; col++) {
                    const Vec3 centre = scene.pixel_centre(k, double(row), double(col));
                    double sum = 0.0;
                    for (int jv = 0; jv < K; jv++)
                        for (int ju = 0; ju < K; ju++) {
                            const double ou = offsets[size_t(ju)], ov = offsets[size_t(jv)];
                            const Vec3 p{centre[0] + ou * u[0] + ov * v[0], centre[1] + ou * u[1] + ov * v[1],
                                         centre[2] + ou * u[2] + ov * v[2]};
                            // cone: a = source, r = point - source, t in [0, 1];
                            // parallel: a = point, r = beam direction, all t.
                            const Vec3 a = cone ? first : p;
                            const Vec3 r = cone ? Vec3{p[0] - first[0], p[1] - first[1], p[2] - first[2]} : first;
                            double t_lo = cone ? 0.0 : -inf, t_hi = cone ? 1.0 : inf;
                            if (!clip_to_box(grid, a, r, t_lo, t_hi)) continue;
                            if (!cone)
                                for (size_t e = 0; e < ells.size(); e++) A[e] = ells[e].point(a);
                            sum += integral_t(ells, A.data(), r, t_lo, t_hi) * std::sqrt(dot(r, r));
                        }
                    out.at(k, row, col) = static_cast<float>(sum * inv_rays);
                }
        }
    }
    return out;
}

}  // namespace gjp
