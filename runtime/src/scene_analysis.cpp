#include "gjp/scene_analysis.h"

#include <cmath>

#include "ray_family.h"

namespace gjp {

namespace {

// The driving axis of a direction, ties to the lowest index (DESIGN.md).
int driving_axis(const double r[3]) {
    int m = 0;
    for (int k = 1; k < 3; k++)
        if (std::abs(r[k]) > std::abs(r[m])) m = k;
    return m;
}

}  // namespace

SceneTraits analyse_scene(const Scene &scene) {
    namespace rf = ray_family;
    SceneTraits traits;
    const std::vector<float> g32 = pipeline_geometry(scene);
    bool shared = true;
    const int64_t rows = scene.detector.rows, cols = scene.detector.cols;
    for (int64_t k = 0; k < scene.n_angles(); k++) {
        const float *g = &g32[size_t(k) * rf::size];
        // In-plane parts independent of the row, bit for bit.
        if (g[rf::Av + 0] != 0.0f || g[rf::Av + 1] != 0.0f || g[rf::sv] != 0.0f) shared = false;
        // The direction is affine in (col, row) and its driving axis changes
        // only where two |r_k| cross; every row and column is checked, on the
        // prepared floats, to decide which axes occur.
        for (int64_t row = 0; row < rows; row++)
            for (int64_t col = 0; col < cols; col++) {
                const double c = double(col), w = double(row);
                const double s = double(g[rf::s00]) + c * g[rf::su] + w * g[rf::sv];
                double r[3];
                for (int i = 0; i < 3; i++) {
                    const double A = double(g[rf::A00 + i]) + c * g[rf::Au + i] + w * g[rf::Av + i];
                    r[i] = scene.beam == BeamKind::cone ? A + s * g[rf::n + i] : double(g[rf::n + i]);
                }
                const int m = driving_axis(r);
                traits.drives[size_t(m)] = true;
                // A margin keeps float rounding in the pipeline from tipping z.
                if (std::abs(r[2]) >= 0.999 * std::max(std::abs(r[0]), std::abs(r[1]))) shared = false;
            }
    }
    traits.columns_share_in_plane_line = shared && !traits.drives[2];
    return traits;
}

}  // namespace gjp
