#include "gjp/scene_analysis.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "gjp/column_shared_blocks.h"
#include "gjp/ray_family.h"
#include "gjp/voxel_driven.h"

namespace gjp {

namespace {

// The driving axis of a direction, ties to the lowest index (docs/conventions.md).
int driving_axis(const double r[3]) {
    int m = 0;
    for (int k = 1; k < 3; k++)
        if (std::abs(r[k]) > std::abs(r[m])) m = k;
    return m;
}

// z "never drives" where |r_z| stays under this fraction of the larger
// in-plane component: a margin that keeps float rounding in the pipelines
// from tipping the driving axis (or a tie) to z.
constexpr double z_never_drives = 0.999;

// The axes with the one the detector rows step along most as z.
AxisOrder rows_axis_as_z(const Scene &scene) {
    // The rows' step in voxels along each world axis, over all views.
    std::array<double, 3> along{0.0, 0.0, 0.0};
    for (const GeometryRow &g : scene.views)
        for (int k = 0; k < 3; k++) along[size_t(k)] += std::abs(g[size_t(9 + k)]) / scene.volume.spacing[size_t(k)];
    int rows_axis = 2;  // z unless another axis is strictly ahead: ties keep the identity
    for (int k = 0; k < 2; k++)
        if (along[size_t(k)] > along[size_t(rows_axis)]) rows_axis = k;
    AxisOrder order;
    int next = 0;
    for (int k = 0; k < 3; k++)
        if (k != rows_axis) order.world[size_t(next++)] = k;
    order.world[2] = rows_axis;
    return order;
}

// Scene::pixel_centre's column positions and the source (or the ray) of one
// view, in grid units of the pipelines' x and y.
struct ColumnLines {
    std::array<double, 2> source_or_ray{};
    std::vector<std::array<double, 2>> pixels;
};

ColumnLines column_lines(const Scene &scene, int64_t view) {
    const VolumeGrid &v = scene.volume;
    const GeometryRow &g = scene.views[size_t(view)];
    ColumnLines lines;
    if (scene.beam == BeamKind::cone) {
        const auto s = v.to_grid({g[0], g[1], g[2]});
        lines.source_or_ray = {s[0], s[1]};
    } else {
        lines.source_or_ray = {g[0] / v.spacing[0], g[1] / v.spacing[1]};
    }
    for (int64_t c = 0; c < scene.detector.cols; c++) {
        const auto p = v.to_grid(scene.pixel_centre(view, 0.0, double(c)));
        lines.pixels.push_back({p[0], p[1]});
    }
    return lines;
}

// The column gap of SceneTraits for a scene whose columns share their
// in-plane line (in the pipelines' axes). Each sample touches voxel lines
// whose centres lie within 1 of its column's line, so two columns touch the
// same voxel line only where their lines come within 2 (2.5 here: a margin).
int64_t column_gap(const Scene &scene) {
    constexpr double apart = 2.5;
    const double nx = double(scene.volume.shape[0]), ny = double(scene.volume.shape[1]);
    const int64_t cols = scene.detector.cols;
    int64_t gap = 1;
    for (int64_t k = 0; k < scene.n_angles(); k++) {
        const ColumnLines l = column_lines(scene, k);
        // The smallest step between neighbouring columns' lines, as an angle
        // about the source (cone) or a distance across the rays (parallel).
        double step = INFINITY, needed = 0.0;
        if (scene.beam == BeamKind::cone) {
            const auto [sx, sy] = l.source_or_ray;
            // The touched voxels' centres lie in [-1, n] (the border included).
            const double dx = std::max({-1.0 - sx, 0.0, sx - nx}), dy = std::max({-1.0 - sy, 0.0, sy - ny});
            const double nearest = std::hypot(dx, dy);
            if (nearest <= apart) return 0;
            needed = std::asin(apart / nearest);
            for (int64_t c = 0; c + 1 < cols; c++) {
                const double a0 = std::atan2(l.pixels[size_t(c)][1] - sy, l.pixels[size_t(c)][0] - sx);
                const double a1 = std::atan2(l.pixels[size_t(c + 1)][1] - sy, l.pixels[size_t(c + 1)][0] - sx);
                double d = std::abs(a1 - a0);
                if (d > M_PI) d = 2.0 * M_PI - d;
                step = std::min(step, d);
            }
        } else {
            const auto [rx, ry] = l.source_or_ray;
            const double norm = std::hypot(rx, ry);
            if (norm == 0.0) return 0;
            needed = apart;
            for (int64_t c = 0; c + 1 < cols; c++) {
                const double ex = l.pixels[size_t(c + 1)][0] - l.pixels[size_t(c)][0];
                const double ey = l.pixels[size_t(c + 1)][1] - l.pixels[size_t(c)][1];
                step = std::min(step, std::abs(ex * ry - ey * rx) / norm);
            }
        }
        if (cols < 2) continue;
        if (!(step > 0.0)) return 0;
        // (Neighbouring steps are all >= step: `gap` columns span >= gap * step.)
        const double g = std::ceil(needed / step);
        if (g > double(cols)) return 0;
        gap = std::max(gap, int64_t(g));
    }
    return gap;
}

// SceneTraits::voxel_lines_share_column, in the scene's own axes.
bool voxel_lines_share_column(const Scene &scene) {
    namespace vg = voxel_geometry;
    const std::vector<float> table = voxel_driven_geometry(scene);
    for (int64_t k = 0; k < scene.n_angles(); k++) {
        const float *g = &table[size_t(k) * vg::size];
        if (g[vg::col_h + 2] != 0.0f || g[vg::w + 2] != 0.0f) return false;
    }
    return true;
}

}  // namespace

AxisOrder pipeline_axes(const Scene &scene) {
    const AxisOrder rows_along_z = rows_axis_as_z(scene);
    return rows_along_z.is_identity() ? rows_along_z : analyse_scene(scene).axes;
}

bool column_shared_transpose_runs(const SceneTraits &traits) {
    return traits.columns_share_in_plane_line && traits.column_gap > 0 &&
           traits.column_gap <= column_shared_backward_column_block + 1;
}

double column_shared_z_increment_limit(int plane_block) {
    return column_shared_largest_z_increment(plane_block);
}

int largest_plane_block(const SceneTraits &traits) {
    for (int block = column_shared_plane_block; block >= 2; block--)
        if (traits.largest_z_increment <= column_shared_largest_z_increment(block)) return block;
    return 0;
}

SceneTraits analyse_scene(const Scene &world_scene) {
    const AxisOrder rows_along_z = rows_axis_as_z(world_scene);
    if (!rows_along_z.is_identity()) {
        // Only where that axis never comes near driving a ray: ties of the
        // driving axis then stay between the other two, whose order is kept,
        // so the relabelled pipelines take the same sampling planes as the world's.
        SceneTraits relabelled = analyse_scene(world_scene, rows_along_z);
        if (relabelled.largest_z_increment < z_never_drives) return relabelled;
    }
    return analyse_scene(world_scene, AxisOrder{});
}

SceneTraits analyse_scene(const Scene &world_scene, const AxisOrder &axes) {
    namespace rf = ray_family;
    const Scene scene = relabel_axes(world_scene, axes);
    SceneTraits traits;
    traits.axes = axes;
    const std::vector<float> g32 = pipeline_geometry(scene);
    bool shared = true;
    const int64_t rows = scene.detector.rows, cols = scene.detector.cols;
    for (int64_t k = 0; k < scene.n_angles(); k++) {
        const float *g = &g32[size_t(k) * rf::size];
        // In-plane parts independent of the row, bit for bit.
        const bool rows_share = g[rf::Av + 0] == 0.0f && g[rf::Av + 1] == 0.0f && g[rf::sv] == 0.0f;
        if (!rows_share) shared = false;
        // The direction is affine in (col, row). Where the rows share their
        // in-plane part, x against y is decided per column and |r_z| is
        // largest at the first or the last row, so those two rows tell which
        // axes drive; otherwise every pixel is looked at.
        const int64_t row_step = rows_share ? std::max<int64_t>(rows - 1, 1) : 1;
        for (int64_t row = 0; row < rows; row += row_step)
            for (int64_t col = 0; col < cols; col++) {
                const double c = double(col), w = double(row);
                const double s = double(g[rf::s00]) + c * g[rf::su] + w * g[rf::sv];
                double r[3];
                for (int i = 0; i < 3; i++) {
                    const double A = double(g[rf::A00 + i]) + c * g[rf::Au + i] + w * g[rf::Av + i];
                    r[i] = scene.beam == BeamKind::cone ? A + s * g[rf::n + i] : double(g[rf::n + i]);
                }
                traits.drives[size_t(driving_axis(r))] = true;
                // A margin keeps float rounding in the pipeline from tipping z.
                const double in_plane = std::max(std::abs(r[0]), std::abs(r[1]));
                if (std::abs(r[2]) >= z_never_drives * in_plane) shared = false;
                traits.largest_z_increment =
                    std::max(traits.largest_z_increment, in_plane > 0.0 ? std::abs(r[2]) / in_plane : INFINITY);
            }
    }
    traits.columns_share_in_plane_line = shared && !traits.drives[2];
    if (traits.columns_share_in_plane_line) traits.column_gap = column_gap(scene);
    traits.voxel_lines_share_column = voxel_lines_share_column(scene);
    return traits;
}

double count_ray_samples(const Scene &scene) {
    const VolumeGrid &v = scene.volume;
    double total = 0.0;
    const int64_t rows = scene.detector.rows, cols = scene.detector.cols;
#pragma omp parallel for reduction(+ : total) schedule(dynamic)
    for (int64_t angle = 0; angle < scene.n_angles(); angle++) {
        const GeometryRow &g = scene.views[size_t(angle)];
        for (int64_t row = 0; row < rows; row++)
            for (int64_t col = 0; col < cols; col++) {
                const std::array<double, 3> pixel = v.to_grid(scene.pixel_centre(angle, double(row), double(col)));
                std::array<double, 3> a{}, r{};
                for (int k = 0; k < 3; k++) {
                    const double source_or_ray = scene.beam == BeamKind::cone ? v.to_grid({g[0], g[1], g[2]})[size_t(k)]
                                                                              : g[size_t(k)] / v.spacing[size_t(k)];
                    a[k] = scene.beam == BeamKind::cone ? source_or_ray : pixel[k];
                    r[k] = scene.beam == BeamKind::cone ? pixel[k] - source_or_ray : source_or_ray;
                }
                const int m = driving_axis(r.data());
                double lo = 0.0, hi = double(v.shape[m] - 1);
                for (int k = 0; k < 3; k++) {
                    if (k == m) continue;
                    const double rt = r[k] / r[m], o = a[k] - a[m] * rt;
                    if (rt == 0.0) {
                        if (o < -1.0 || o > double(v.shape[k])) hi = -1.0;
                        continue;
                    }
                    const double t0 = (-1.0 - o) / rt, t1 = (double(v.shape[k]) - o) / rt;
                    lo = std::max(lo, std::min(t0, t1));
                    hi = std::min(hi, std::max(t0, t1));
                }
                if (scene.beam == BeamKind::cone) {
                    lo = std::max(lo, std::min(a[m], a[m] + r[m]));
                    hi = std::min(hi, std::max(a[m], a[m] + r[m]));
                }
                const double n = std::floor(hi) - std::ceil(lo) + 1.0;
                if (n > 0.0) total += n;
            }
    }
    return total;
}

}  // namespace gjp
