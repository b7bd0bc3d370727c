// Exact line integrals of the modified Shepp-Logan phantom (analytic.h).
//
// Frames: world p (mm) -> normalised n_k = (p_k - offset_k) / h_k with
// h_k = shape_k * spacing_k / 2 (phantom.cpp's mapping) -> rotated q = R n
// (rotation(), as inside() uses it) -> scaled s = ((q0-x0)/a, (q1-y0)/b,
// (q2-z0)/c), where the ellipsoid is |s| <= 1. All three maps are affine, so
// one matrix M = S R H^-1 and one vector c take a world point to s = M p - c,
// and a line a + t r to A + t B with A = M a - c, B = M r: the roots of
// |A + t B|^2 = 1 bound the chord, whose length is (t2 - t1) |r| in mm.

#include "gjp/analytic.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include "gjp/error.h"
#include "vec3.h"

namespace gjp {

namespace {

using namespace vec3;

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
        return {m[0] * p[0] + m[1] * p[1] + m[2] * p[2] - c[0], m[3] * p[0] + m[4] * p[1] + m[5] * p[2] - c[1],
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
inline double integral_t(const std::vector<WorldEllipsoid> &ells, const Vec3 *A, const Vec3 &r, double t_lo,
                         double t_hi) {
    double sum = 0.0;
    for (size_t e = 0; e < ells.size(); e++) {
        double t1, t2;
        if (!ball_roots(A[e], ells[e].direction(r), t1, t2)) continue;
        const double len = std::min(t2, t_hi) - std::max(t1, t_lo);
        if (len > 0.0) sum += ells[e].density * len;
    }
    return sum;
}

double ray_integral(const VolumeGrid &grid, const std::vector<WorldEllipsoid> &ells, const Vec3 &a, const Vec3 &r,
                    bool segment, std::vector<Vec3> &scratch) {
    const double inf = std::numeric_limits<double>::infinity();
    double t_lo = segment ? 0.0 : -inf, t_hi = segment ? 1.0 : inf;
    if (!clip_to_box(grid, a, r, t_lo, t_hi)) return 0.0;
    scratch.resize(ells.size());
    for (size_t e = 0; e < ells.size(); e++) scratch[e] = ells[e].point(a);
    return integral_t(ells, scratch.data(), r, t_lo, t_hi) * std::sqrt(dot(r, r));
}

// Whether every ellipsoid lies inside the normalised cube [-1, 1]^3: the
// extent of {n : |S (R n - c0)| <= 1} along axis k is R^T c0 +- the norm of
// column k of R^T S^-1, i.e. sqrt(sum_i (axis_i R_ik)^2).
bool ellipsoids_inside_cube(const std::vector<Ellipsoid> &ellipsoids) {
    for (const Ellipsoid &e : ellipsoids) {
        const std::array<double, 9> r = rotation(e);
        const double axis[3] = {e.a, e.b, e.c}, centre[3] = {e.x0, e.y0, e.z0};
        for (int k = 0; k < 3; k++) {
            double c = 0.0, h2 = 0.0;
            for (int i = 0; i < 3; i++) {
                c += r[3 * i + k] * centre[i];
                h2 += (axis[i] * r[3 * i + k]) * (axis[i] * r[3 * i + k]);
            }
            if (std::fabs(c) + std::sqrt(h2) > 1.0) return false;
        }
    }
    return true;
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
    if (subpixels < 1) throw Error("analytic projections: subpixels must be >= 1, got " + std::to_string(subpixels));
    validate_scene(scene);
    const int K = subpixels;
    const size_t n_sub = size_t(K) * size_t(K);
    const VolumeGrid &grid = scene.volume;
    const std::vector<WorldEllipsoid> ells = prepare(modified_shepp_logan(), grid);
    const size_t n_ells = ells.size();
    const int64_t n = scene.n_angles(), rows = scene.detector.rows, cols = scene.detector.cols;
    const bool cone = scene.beam == BeamKind::cone;
    const double inf = std::numeric_limits<double>::infinity();
    // Sub-ray j = jv * K + ju sits at (ou, ov) = (off[ju], off[jv]) around the pixel centre.
    std::vector<double> sub_u(n_sub), sub_v(n_sub);
    for (size_t j = 0; j < n_sub; j++) {
        sub_u[j] = (double(j % size_t(K)) + 0.5) / K - 0.5;
        sub_v[j] = (double(j / size_t(K)) + 0.5) / K - 0.5;
    }
    // The table's ellipsoids lie inside the cube, so clipping to the box
    // changes no chord: the t range of a ray is then [0, 1] (cone) or all t.
    const bool contained = ellipsoids_inside_cube(modified_shepp_logan());
    const double inv_rays = 1.0 / double(n_sub);

    Projections out(n, rows, cols);
#pragma omp parallel
    {
        // Per sub-ray: t range, accumulated density x t length.
        std::vector<double> t_lo(n_sub), t_hi(n_sub), acc(n_sub), rlen(n_sub);
        // Per ellipsoid, in its frame: A = A0 + ou Au + ov Av, B = B0 + ou Bu + ov Bv
        // (cone: A from the source, B from the pixel - source; parallel: A from
        // the pixel, B the beam direction).
        std::vector<Vec3> A0(n_ells), Au(n_ells), Av(n_ells), B0(n_ells), Bu(n_ells), Bv(n_ells);
        // How far the sub-rays of a pixel can stray from its central ray (see below).
        std::vector<double> spread(n_ells);
        const double *su = sub_u.data(), *sv = sub_v.data();
#pragma omp for schedule(dynamic)
        for (int64_t k = 0; k < n; k++) {
            const GeometryRow &g = scene.views[size_t(k)];
            const Vec3 first{g[0], g[1], g[2]}, u{g[6], g[7], g[8]}, v{g[9], g[10], g[11]};
            for (size_t e = 0; e < n_ells; e++) {
                if (cone) {
                    A0[e] = ells[e].point(first);
                    Au[e] = Av[e] = Vec3{0.0, 0.0, 0.0};
                    Bu[e] = ells[e].direction(u);
                    Bv[e] = ells[e].direction(v);
                } else {
                    Au[e] = ells[e].direction(u);
                    Av[e] = ells[e].direction(v);
                    B0[e] = ells[e].direction(first);
                    Bu[e] = Bv[e] = Vec3{0.0, 0.0, 0.0};
                }
                spread[e] = 0.5 * (std::sqrt(dot(Au[e], Au[e])) + std::sqrt(dot(Av[e], Av[e])) +
                                   std::sqrt(dot(Bu[e], Bu[e])) + std::sqrt(dot(Bv[e], Bv[e])));
            }
            for (int64_t row = 0; row < rows; row++)
                for (int64_t col = 0; col < cols; col++) {
                    const Vec3 centre = scene.pixel_centre(k, double(row), double(col));
                    for (size_t j = 0; j < n_sub; j++) {
                        const Vec3 p{centre[0] + su[j] * u[0] + sv[j] * v[0], centre[1] + su[j] * u[1] + sv[j] * v[1],
                                     centre[2] + su[j] * u[2] + sv[j] * v[2]};
                        const Vec3 a = cone ? first : p;
                        const Vec3 r = cone ? Vec3{p[0] - first[0], p[1] - first[1], p[2] - first[2]} : first;
                        rlen[j] = std::sqrt(dot(r, r));
                        t_lo[j] = cone ? 0.0 : -inf;
                        t_hi[j] = cone ? 1.0 : inf;
                        if (!contained && !clip_to_box(grid, a, r, t_lo[j], t_hi[j])) t_hi[j] = t_lo[j] = 0.0;
                        acc[j] = 0.0;
                    }
                    for (size_t e = 0; e < n_ells; e++) {
                        if (cone) {
                            B0[e] =
                                ells[e].direction({centre[0] - first[0], centre[1] - first[1], centre[2] - first[2]});
                        } else {
                            A0[e] = ells[e].point(centre);
                        }
                        const Vec3 a0 = A0[e], au = Au[e], av = Av[e], b0 = B0[e], bu = Bu[e], bv = Bv[e];
                        // Skip an ellipsoid that the pixel's whole bundle of sub-rays
                        // misses. In the ellipsoid's frame the central line lies at
                        // distance d0 = |A0 x B0| / |B0| from the centre (the unit
                        // ball). Parallel: a sub-line is that line moved by at most
                        // |A - A0| <= spread. Cone: all sub-rays leave A0, and
                        // |B/|B| - B0/|B0|| <= 2 |B - B0| / |B0| <= 2 spread / |B0|,
                        // which moves the distance by at most |A0| times that.
                        {
                            const double nb = std::sqrt(dot(b0, b0));
                            const Vec3 c{a0[1] * b0[2] - a0[2] * b0[1], a0[2] * b0[0] - a0[0] * b0[2],
                                         a0[0] * b0[1] - a0[1] * b0[0]};
                            const double d0 = std::sqrt(dot(c, c)) / nb;
                            const double moved = cone ? 2.0 * std::sqrt(dot(a0, a0)) * spread[e] / nb : spread[e];
                            if (d0 - moved > 1.0 + 1e-9) continue;
                        }
                        const double density = ells[e].density;
                        double *accp = acc.data();
                        const double *lo = t_lo.data(), *hi = t_hi.data();
                        // Branch-free over the sub-rays (vectorisable): a missing
                        // line has disc <= 0, so s = 0, t1 = t2 and no length.
#pragma omp simd
                        for (size_t j = 0; j < n_sub; j++) {
                            const double ou = su[j], ov = sv[j];
                            const double ax = a0[0] + ou * au[0] + ov * av[0], ay = a0[1] + ou * au[1] + ov * av[1],
                                         az = a0[2] + ou * au[2] + ov * av[2];
                            const double bx = b0[0] + ou * bu[0] + ov * bv[0], by = b0[1] + ou * bu[1] + ov * bv[1],
                                         bz = b0[2] + ou * bu[2] + ov * bv[2];
                            const double aa = ax * ax + ay * ay + az * az, ab = ax * bx + ay * by + az * bz,
                                         bb = bx * bx + by * by + bz * bz;
                            const double disc = ab * ab - bb * (aa - 1.0);
                            const double s = std::sqrt(disc > 0.0 ? disc : 0.0);
                            const double inv = 1.0 / bb;
                            const double t1 = (-ab - s) * inv, t2 = (-ab + s) * inv;
                            // (ternaries, not fmin/fmax: those are library calls without -ffast-math)
                            const double len = (t2 < hi[j] ? t2 : hi[j]) - (t1 > lo[j] ? t1 : lo[j]);
                            accp[j] += len > 0.0 ? density * len : 0.0;
                        }
                    }
                    double sum = 0.0;
                    for (size_t j = 0; j < n_sub; j++) sum += acc[j] * rlen[j];
                    out.at(k, row, col) = static_cast<float>(sum * inv_rays);
                }
        }
    }
    return out;
}

}  // namespace gjp
