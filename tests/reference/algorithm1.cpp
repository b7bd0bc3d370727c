#include "algorithm1.h"

#include <cmath>
#include <stdexcept>

namespace gjp::reference {

Kernel parse_kernel(Model model) {
    if (model == Model::gjp_lin) return Kernel::lin;
    if (model == Model::gjp_spl) return Kernel::spl;
    throw std::invalid_argument("reference: unknown model '" + std::string(name_of(model)) + "'");
}

double kernel_weight(Kernel kernel, double d) {
    if (kernel == Kernel::lin) return 1.0 - d;
    return 1.0 - 3.0 * d * d + 2.0 * d * d * d;
}

std::array<double, 3> point_to_grid(const VolumeGrid &grid, const std::array<double, 3> &p) {
    std::array<double, 3> g{};
    for (int k = 0; k < 3; k++) g[k] = (p[k] - grid.offset[k]) / grid.spacing[k] + (double(grid.shape[k]) - 1.0) / 2.0;
    return g;
}

std::array<double, 3> direction_to_grid(const VolumeGrid &grid, const std::array<double, 3> &d) {
    return {d[0] / grid.spacing[0], d[1] / grid.spacing[1], d[2] / grid.spacing[2]};
}

std::array<double, 3> pixel_centre_mm(const Scene &scene, int64_t angle, int64_t row, int64_t col) {
    const GeometryRow &g = scene.views.at(static_cast<size_t>(angle));
    const double a = double(col) - (double(scene.detector.cols) - 1.0) / 2.0;
    const double b = double(row) - (double(scene.detector.rows) - 1.0) / 2.0;
    std::array<double, 3> p{};
    for (int k = 0; k < 3; k++) p[k] = g[3 + k] + a * g[6 + k] + b * g[9 + k];
    return p;
}

namespace {

// volume value at integer grid point, zero outside [0, N_k).
double voxel(const Volume &v, int64_t ix, int64_t iy, int64_t iz) {
    if (ix < 0 || iy < 0 || iz < 0 || ix >= v.shape[0] || iy >= v.shape[1] || iz >= v.shape[2]) return 0.0;
    return double(v.at(ix, iy, iz));
}

}  // namespace

double ray_integral_grid(const Volume &volume, const VolumeGrid &grid, const std::array<double, 3> &a,
                         const std::array<double, 3> &r, bool segment, Kernel kernel) {
    // Driving axis: argmax |r_k|, ties to the lowest index.
    int m = 0;
    for (int k = 1; k < 3; k++)
        if (std::abs(r[k]) > std::abs(r[m])) m = k;
    if (r[m] == 0.0) return 0.0;  // degenerate ray

    std::array<double, 3> rt{};
    for (int k = 0; k < 3; k++) rt[k] = r[k] / r[m];
    rt[m] = 1.0;

    double step_mm = 0.0;  // |rt (.) spacing|
    for (int k = 0; k < 3; k++) step_mm += (rt[k] * grid.spacing[k]) * (rt[k] * grid.spacing[k]);
    step_mm = std::sqrt(step_mm);

    const int64_t n_m = volume.shape[m];
    double acc = 0.0;
    for (int64_t i = 0; i < n_m; i++) {
        if (segment) {
            const double t = (double(i) - a[m]) / r[m];
            if (t < 0.0 || t > 1.0) continue;
        }
        std::array<double, 3> p{};
        for (int k = 0; k < 3; k++) p[k] = a[k] + (double(i) - a[m]) * rt[k];
        p[m] = double(i);

        std::array<int64_t, 3> fl{}, cl{};
        std::array<double, 3> wfl{}, wcl{};
        for (int k = 0; k < 3; k++) {
            const double f = std::floor(p[k]);
            fl[k] = static_cast<int64_t>(f);
            cl[k] = static_cast<int64_t>(std::ceil(p[k]));
            wfl[k] = kernel_weight(kernel, p[k] - f);
            wcl[k] = 1.0 - wfl[k];
        }
        wfl[m] = 1.0;
        wcl[m] = 1.0;
        // Eq. 15: (fl,fl,fl), (fl,cl,cl), (cl,fl,cl), (cl,cl,fl).
        const double sample = voxel(volume, fl[0], fl[1], fl[2]) * wfl[0] * wfl[1] * wfl[2] +
                              voxel(volume, fl[0], cl[1], cl[2]) * wfl[0] * wcl[1] * wcl[2] +
                              voxel(volume, cl[0], fl[1], cl[2]) * wcl[0] * wfl[1] * wcl[2] +
                              voxel(volume, cl[0], cl[1], fl[2]) * wcl[0] * wcl[1] * wfl[2];
        acc += sample;
    }
    return acc * step_mm;
}

double ray_integral_mm(const Volume &volume, const VolumeGrid &grid, const std::array<double, 3> &a_mm,
                       const std::array<double, 3> &r_mm, bool segment, Kernel kernel) {
    return ray_integral_grid(volume, grid, point_to_grid(grid, a_mm), direction_to_grid(grid, r_mm), segment, kernel);
}

double reference_pixel(const Volume &volume, const Scene &scene, int64_t angle, int64_t row, int64_t col,
                       Kernel kernel) {
    const GeometryRow &g = scene.views.at(static_cast<size_t>(angle));
    const std::array<double, 3> pix = pixel_centre_mm(scene, angle, row, col);
    const std::array<double, 3> first{g[0], g[1], g[2]};
    if (scene.beam == BeamKind::cone) {
        const std::array<double, 3> r{pix[0] - first[0], pix[1] - first[1], pix[2] - first[2]};
        return ray_integral_mm(volume, scene.volume, first, r, true, kernel);
    }
    return ray_integral_mm(volume, scene.volume, pix, first, false, kernel);
}

Projections reference_forward(const Volume &volume, const Scene &scene, Model model) {
    const Kernel kernel = parse_kernel(model);
    if (volume.shape != scene.volume.shape)
        throw std::invalid_argument("reference: volume shape does not match the scene");
    Projections out(scene.n_angles(), scene.detector.rows, scene.detector.cols);
    const int64_t n = scene.n_angles(), rows = scene.detector.rows, cols = scene.detector.cols;
#pragma omp parallel for schedule(dynamic, 1) collapse(2)
    for (int64_t angle = 0; angle < n; angle++)
        for (int64_t row = 0; row < rows; row++)
            for (int64_t col = 0; col < cols; col++)
                out.at(angle, row, col) = static_cast<float>(reference_pixel(volume, scene, angle, row, col, kernel));
    return out;
}

}  // namespace gjp::reference
