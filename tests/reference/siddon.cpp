#include "siddon.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <vector>

namespace gjp::reference {

double siddon_ray_grid(const Volume &volume, const VolumeGrid &grid, const std::array<double, 3> &a,
                       const std::array<double, 3> &r, bool segment) {
    // The box of voxels: [-1/2, N_k - 1/2] along each axis (grid units).
    double t_min = segment ? 0.0 : -1e300, t_max = segment ? 1.0 : 1e300;
    for (int k = 0; k < 3; k++) {
        const double lo = -0.5, hi = double(volume.shape[k]) - 0.5;
        if (r[k] == 0.0) {
            if (a[k] <= lo || a[k] >= hi) return 0.0;  // on or outside a face
            continue;
        }
        const double t0 = (lo - a[k]) / r[k], t1 = (hi - a[k]) / r[k];
        t_min = std::max(t_min, std::min(t0, t1));
        t_max = std::min(t_max, std::max(t0, t1));
    }
    if (!(t_max > t_min)) return 0.0;
    // Every crossing of a boundary plane j - 1/2 inside (t_min, t_max).
    std::vector<double> t{t_min, t_max};
    for (int k = 0; k < 3; k++) {
        if (r[k] == 0.0) continue;
        for (int64_t j = 0; j <= volume.shape[k]; j++) {
            const double tj = (double(j) - 0.5 - a[k]) / r[k];
            if (tj > t_min && tj < t_max) t.push_back(tj);
        }
    }
    std::sort(t.begin(), t.end());
    double len_r = 0.0;  // |r| in mm
    for (int k = 0; k < 3; k++) len_r += (r[k] * grid.spacing[k]) * (r[k] * grid.spacing[k]);
    len_r = std::sqrt(len_r);
    double acc = 0.0;
    for (size_t q = 0; q + 1 < t.size(); q++) {
        const double dt = t[q + 1] - t[q];
        if (dt <= 0.0) continue;
        const double tm = 0.5 * (t[q] + t[q + 1]);
        int64_t idx[3];
        bool in = true;
        for (int k = 0; k < 3; k++) {
            idx[k] = static_cast<int64_t>(std::floor(a[k] + tm * r[k] + 0.5));
            in = in && idx[k] >= 0 && idx[k] < volume.shape[k];
        }
        if (in) acc += double(volume.at(idx[0], idx[1], idx[2])) * dt * len_r;
    }
    return acc;
}

Projections siddon_forward(const Volume &volume, const Scene &scene, Model model) {
    int sub = 0;
    if (model == Model::pencil) sub = 1;
    else if (model == Model::pencil_2x2) sub = 2;
    else throw std::invalid_argument("siddon reference: unknown model '" + std::string(name_of(model)) + "'");
    if (volume.shape != scene.volume.shape)
        throw std::invalid_argument("siddon reference: volume shape does not match the scene");
    const int64_t n = scene.n_angles(), rows = scene.detector.rows, cols = scene.detector.cols;
    Projections out(n, rows, cols);
    const bool cone = scene.beam == BeamKind::cone;
#pragma omp parallel for schedule(dynamic, 1) collapse(2)
    for (int64_t angle = 0; angle < n; angle++)
        for (int64_t row = 0; row < rows; row++)
            for (int64_t col = 0; col < cols; col++) {
                const GeometryRow &g = scene.views[static_cast<size_t>(angle)];
                double acc = 0.0;
                for (int sr = 0; sr < sub; sr++)
                    for (int sc = 0; sc < sub; sc++) {
                        // Sub-pixel centre, in pixel units from the pixel centre.
                        const double dc = (double(sc) + 0.5) / sub - 0.5, dr = (double(sr) + 0.5) / sub - 0.5;
                        const double a_pix = double(col) + dc - (double(cols) - 1.0) / 2.0;
                        const double b_pix = double(row) + dr - (double(rows) - 1.0) / 2.0;
                        std::array<double, 3> pix{}, first{g[0], g[1], g[2]};
                        for (int k = 0; k < 3; k++) pix[k] = g[3 + k] + a_pix * g[6 + k] + b_pix * g[9 + k];
                        std::array<double, 3> a{}, r{};
                        if (cone) {
                            for (int k = 0; k < 3; k++) r[k] = pix[k] - first[k];
                            a = point_to_grid(scene.volume, first);
                        } else {
                            r = first;
                            a = point_to_grid(scene.volume, pix);
                        }
                        acc += siddon_ray_grid(volume, scene.volume, a, direction_to_grid(scene.volume, r), cone);
                    }
                out.at(angle, row, col) = static_cast<float>(acc / double(sub * sub));
            }
    return out;
}

bool knows_model(Model model) {
    return model == Model::gjp_lin || model == Model::gjp_spl || model == Model::pencil || model == Model::pencil_2x2;
}

Projections reference_forward_any(const Volume &volume, const Scene &scene, Model model) {
    if (model == Model::pencil || model == Model::pencil_2x2) return siddon_forward(volume, scene, model);
    return reference_forward(volume, scene, model);
}

}  // namespace gjp::reference
