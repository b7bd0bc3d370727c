// Test objects rasterised on a volume grid: the 3D modified Shepp-Logan
// phantom and the benchmark cylinder.
//
// Normalised coordinates: the world position minus the grid's offset, divided
// by half the box extent per axis (shape[k] * spacing[k] / 2). With the voxel
// centres of docs/conventions.md the spacing cancels: a sample at fractional voxel
// position ix + t (t in [-0.5, 0.5]) sits at xn = (2 (ix + t) + 1) / Nx - 1.

#include "gjp/phantom.h"

#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "gjp/error.h"
#include "gjp/shepp_logan_table.h"

namespace gjp {

const std::vector<Ellipsoid> &modified_shepp_logan() {
    // Schabel's phantom3d "Modified Shepp-Logan" (Toft 1996, Kak & Slaney).
    //   A      a      b      c      x0     y0      z0    phi  theta  psi
    static const std::vector<Ellipsoid> table = {
        {1.0, .6900, .920, .810, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0},
        {-.8, .6624, .874, .780, 0.0, -.0184, 0.0, 0.0, 0.0, 0.0},
        {-.2, .1100, .310, .220, .22, 0.0, 0.0, -18.0, 0.0, 10.0},
        {-.2, .1600, .410, .280, -.22, 0.0, 0.0, 18.0, 0.0, 10.0},
        {.1, .2100, .250, .410, 0.0, .35, -.15, 0.0, 0.0, 0.0},
        {.1, .0460, .046, .050, 0.0, .1, .25, 0.0, 0.0, 0.0},
        {.1, .0460, .046, .050, 0.0, -.1, .25, 0.0, 0.0, 0.0},
        {.1, .0460, .023, .050, -.08, -.605, 0.0, 0.0, 0.0, 0.0},
        {.1, .0230, .023, .020, 0.0, -.606, 0.0, 0.0, 0.0, 0.0},
        {.1, .0230, .046, .020, .06, -.605, 0.0, 0.0, 0.0, 0.0},
    };
    return table;
}

std::array<double, 9> rotation(const Ellipsoid &e) {
    const double deg = std::acos(-1.0) / 180.0;
    const double phi = e.phi_deg * deg, theta = e.theta_deg * deg, psi = e.psi_deg * deg;
    const double cphi = std::cos(phi), sphi = std::sin(phi);
    const double ctheta = std::cos(theta), stheta = std::sin(theta);
    const double cpsi = std::cos(psi), spsi = std::sin(psi);
    return {cpsi * cphi - ctheta * sphi * spsi,
            cpsi * sphi + ctheta * cphi * spsi,
            spsi * stheta,
            -spsi * cphi - ctheta * sphi * cpsi,
            -spsi * sphi + ctheta * cphi * cpsi,
            cpsi * stheta,
            stheta * sphi,
            -stheta * cphi,
            ctheta};
}

namespace {

// An ellipsoid with its rotation and inverse semi-axes precomputed.
struct Prepared {
    double density;
    std::array<double, 9> r;
    double x0, y0, z0, ia, ib, ic;
    double min_axis;
    explicit Prepared(const Ellipsoid &e)
        : density(e.density),
          r(rotation(e)),
          x0(e.x0),
          y0(e.y0),
          z0(e.z0),
          ia(1.0 / e.a),
          ib(1.0 / e.b),
          ic(1.0 / e.c),
          min_axis(std::fmin(e.a, std::fmin(e.b, e.c))) {}
    // Squared scaled distance: <= 1 inside.
    double rho2(double x, double y, double z) const {
        const double u = (r[0] * x + r[1] * y + r[2] * z - x0) * ia;
        const double v = (r[3] * x + r[4] * y + r[5] * z - y0) * ib;
        const double w = (r[6] * x + r[7] * y + r[8] * z - z0) * ic;
        return u * u + v * v + w * w;
    }
};

void check_args(const VolumeGrid &grid, int supersample, const char *what) {
    if (supersample < 1)
        throw Error(std::string(what) + ": supersample must be >= 1, got " + std::to_string(supersample));
    for (int k = 0; k < 3; ++k)
        if (grid.shape[k] <= 0)
            throw Error(std::string(what) + ": volume shape must be positive, got " + std::to_string(grid.shape[0]) +
                        "x" + std::to_string(grid.shape[1]) + "x" + std::to_string(grid.shape[2]));
}

void check_planes(const VolumeGrid &grid, int64_t first_plane, int64_t planes, const char *what) {
    if (first_plane < 0 || planes < 1 || first_plane + planes > grid.shape[2])
        throw Error(std::string(what) + ": planes " + std::to_string(first_plane) + " .. " +
                    std::to_string(first_plane + planes - 1) + " are not inside the volume's " +
                    std::to_string(grid.shape[2]));
}

// Normalised coordinate of sub-sample j (of K) in voxel i of an axis of n voxels.
inline double norm_coord(int64_t i, int j, int k, int64_t n) {
    const double t = (j + 0.5) / k - 0.5;
    return (2.0 * (static_cast<double>(i) + t) + 1.0) / static_cast<double>(n) - 1.0;
}

}  // namespace

bool inside(const Ellipsoid &e, double x, double y, double z) {
    return Prepared(e).rho2(x, y, z) <= 1.0;
}

void shepp_logan_planes(const VolumeGrid &grid, int supersample, int64_t first_plane, int64_t planes, float *out) {
    check_args(grid, supersample, "shepp_logan");
    check_planes(grid, first_plane, planes, "shepp_logan");
    const int K = supersample;
    const int64_t nx = grid.shape[0], ny = grid.shape[1], nz = grid.shape[2];
    std::vector<Prepared> ells;
    for (const Ellipsoid &e : modified_shepp_logan()) ells.emplace_back(e);
    // Every sample of a voxel lies within this (normalised) distance of its
    // centre; in an ellipsoid's scaled frame that is at most radius / min_axis.
    const double hx = 1.0 / nx, hy = 1.0 / ny, hz = 1.0 / nz;
    const double radius = std::sqrt(hx * hx + hy * hy + hz * hz);
    const double inv_samples = 1.0 / (static_cast<double>(K) * K * K);

#pragma omp parallel for schedule(dynamic)
    for (int64_t iz = first_plane; iz < first_plane + planes; ++iz) {
        std::vector<double> zs(K), ys(K), xs(K);
        for (int j = 0; j < K; ++j) zs[j] = norm_coord(iz, j, K, nz);
        const double cz = norm_coord(iz, 0, 1, nz);
        for (int64_t iy = 0; iy < ny; ++iy) {
            for (int j = 0; j < K; ++j) ys[j] = norm_coord(iy, j, K, ny);
            const double cy = norm_coord(iy, 0, 1, ny);
            for (int64_t ix = 0; ix < nx; ++ix) {
                const double cx = norm_coord(ix, 0, 1, nx);
                double value = 0.0;
                for (const Prepared &e : ells) {
                    // Whole voxel in or out: no need to sample (same result).
                    const double d2 = e.rho2(cx, cy, cz);
                    if (K == 1) {
                        if (d2 <= 1.0) value += e.density;
                        continue;
                    }
                    const double rho = std::sqrt(d2);
                    const double r = radius / e.min_axis * (1.0 + 1e-9) + 1e-12;
                    if (rho - r > 1.0) continue;
                    if (rho + r < 1.0) {
                        value += e.density;
                        continue;
                    }
                    for (int j = 0; j < K; ++j) xs[j] = norm_coord(ix, j, K, nx);
                    int64_t hits = 0;
                    for (int a = 0; a < K; ++a)
                        for (int b = 0; b < K; ++b)
                            for (int c = 0; c < K; ++c) hits += e.rho2(xs[c], ys[b], zs[a]) <= 1.0;
                    value += e.density * static_cast<double>(hits) * inv_samples;
                }
                // 1 - 0.8 - 0.2 leaves -5.6e-17 in double: snap rounding residue to 0.
                if (std::fabs(value) < 1e-12) value = 0.0;
                out[size_t(((iz - first_plane) * ny + iy) * nx + ix)] = static_cast<float>(value);
            }
        }
    }
}

Volume shepp_logan(const VolumeGrid &grid, int supersample) {
    check_args(grid, supersample, "shepp_logan");
    Volume vol(grid.shape);
    shepp_logan_planes(grid, supersample, 0, grid.shape[2], vol.data.data());
    return vol;
}

void cylinder_planes(const VolumeGrid &grid, int supersample, int64_t first_plane, int64_t planes, float *out) {
    check_args(grid, supersample, "cylinder");
    check_planes(grid, first_plane, planes, "cylinder");
    const int K = supersample;
    const int64_t nx = grid.shape[0], ny = grid.shape[1];
    // Every sample lies inside the box, so |zn| <= 1 always holds and the
    // value is the in-plane fraction of samples with xn^2 + yn^2 <= 1.
    std::vector<float> slice(static_cast<size_t>(nx * ny));
    const double inv_samples = 1.0 / (static_cast<double>(K) * K);
    for (int64_t iy = 0; iy < ny; ++iy)
        for (int64_t ix = 0; ix < nx; ++ix) {
            int64_t hits = 0;
            for (int b = 0; b < K; ++b) {
                const double y = norm_coord(iy, b, K, ny);
                for (int c = 0; c < K; ++c) {
                    const double x = norm_coord(ix, c, K, nx);
                    hits += x * x + y * y <= 1.0;
                }
            }
            slice[static_cast<size_t>(iy * nx + ix)] = static_cast<float>(static_cast<double>(hits) * inv_samples);
        }
#pragma omp parallel for
    for (int64_t iz = 0; iz < planes; ++iz) std::copy(slice.begin(), slice.end(), out + size_t(iz * nx * ny));
}

Volume cylinder(const VolumeGrid &grid, int supersample) {
    check_args(grid, supersample, "cylinder");
    Volume vol(grid.shape);
    cylinder_planes(grid, supersample, 0, grid.shape[2], vol.data.data());
    return vol;
}

}  // namespace gjp
