// FDK (filtered backprojection for cone beams) and the field of view.
#include <cmath>

#include "gjp/backward.h"
#include "gjp/error.h"
#include "gjp/plan.h"
#include "gjp/reconstruction.h"
#include "gjp/slabs.h"
#include "gjp/voxel_driven.h"
#include "vec3.h"

namespace gjp {

namespace {

using namespace vec3;

Vec3 part(const GeometryRow &g, int first) {
    return {g[first], g[first + 1], g[first + 2]};
}

}  // namespace

Projections fdk_filtered(const Projections &projections, const Scene &scene, const FdkOptions &options) {
    validate_scene(scene);
    if (projections.n_angles != scene.n_angles() || projections.rows != scene.detector.rows ||
        projections.cols != scene.detector.cols)
        throw Error("FDK: the projections' shape does not match the scene");
    for (float v : projections.data)
        if (!std::isfinite(v)) throw Error("FDK: the projections hold NaN or Inf");
    Projections q = projections;
    std::vector<double> spacing(size_t(scene.n_angles()));
    const Vec3 iso = scene.volume.offset;
    for (int64_t k = 0; k < scene.n_angles(); k++) {
        const GeometryRow &g = scene.views[size_t(k)];
        const double du = norm(part(g, 6));
        if (scene.beam == BeamKind::parallel) {
            spacing[size_t(k)] = du;
            continue;
        }
        const Vec3 source = part(g, 0);
        const Vec3 axis = normalised(add(part(g, 3), source, -1.0));  // the central ray
        const double sdd = dot(add(part(g, 3), source, -1.0), axis);
        const double sod = dot(add(iso, source, -1.0), axis);
        spacing[size_t(k)] = du * sod / sdd;  // the detector scaled to the rotation axis
        // Cosine weight: the cosine of the angle between each pixel's ray and the central ray.
#pragma omp parallel for
        for (int64_t row = 0; row < q.rows; row++)
            for (int64_t col = 0; col < q.cols; col++) {
                const Vec3 ray = add(scene.pixel_centre(k, double(row), double(col)), source, -1.0);
                q.at(k, row, col) *= float(dot(ray, axis) / norm(ray));
            }
    }
    ramp_filter_rows(q, spacing, options.window);
    // Full-scan weight: (1/2) (2 pi / n_angles), every ray seen twice in 360 degrees.
    const float scan_weight = float(M_PI / double(scene.n_angles()));
    for (float &v : q.data) v *= scan_weight;
    return q;
}

void fdk_backproject(const Projections &filtered, const Scene &scene, const FdkOptions &options, float *volume,
                     const SlabSettings &slabs) {
    // In the pipelines' axes (scene_analysis.h): the rotation axis runs
    // fastest, so each vector of voxels along it projects into one detector
    // column of a circular scan, the voxel-driven column-shared form's case.
    const Variant &backprojector = find_variant({Model::voxel_driven, scene, options.backend, Direction::backward});
    check_projection_stack(filtered, size_t(scene.n_angles()), scene.detector.rows, scene.detector.cols);
    if (slabs.planes <= 0 && fits_one_call(scene, backprojector) &&
        (slabs.memory_bytes <= 0.0 || 4.0 * double(NativeLayout(scene).size()) <= slabs.memory_bytes)) {
        const BackwardPlan plan(backprojector, scene);
        std::vector<float> native = plan.layout().zeros();
        plan.backward(filtered.data.data(), all_views(scene.n_angles()), native.data());
        plan.layout().to_file_layout(native.data(), volume);
        return;
    }
    // Too large for one call (or slabs asked for): z-slabs, each voxel a
    // gather of its own, so every slab is exactly its part of the volume.
    SlabSettings settings = slabs;
    if (settings.memory_bytes <= 0.0) settings.memory_bytes = default_memory_limit();
    backward_in_slabs(backprojector, scene, filtered.data.data(), all_views(scene.n_angles()), volume, settings);
}

Volume fdk(const Projections &projections, const Scene &scene, const FdkOptions &options) {
    const Projections q = fdk_filtered(projections, scene, options);
    Volume out(scene.volume.shape);
    fdk_backproject(q, scene, options, out.data.data());
    return out;
}

std::vector<uint8_t> field_of_view(const Scene &scene) {
    validate_scene(scene);
    const std::vector<float> table = voxel_driven_geometry(scene);
    const std::array<int64_t, 3> n = scene.volume.shape;
    std::vector<uint8_t> mask(size_t(scene.volume.voxels()), 1);
    const double max_col = double(scene.detector.cols - 1), max_row = double(scene.detector.rows - 1);
#pragma omp parallel for schedule(dynamic)
    for (int64_t iz = 0; iz < n[2]; iz++)
        for (int64_t iy = 0; iy < n[1]; iy++)
            for (int64_t ix = 0; ix < n[0]; ix++) {
                uint8_t inside = 1;
                for (int64_t k = 0; k < scene.n_angles() && inside; k++) {
                    const float *g = &table[size_t(k) * voxel_driven_geometry_row_size];
                    auto row_dot = [&](int first) {
                        return double(g[first]) * double(ix) + double(g[first + 1]) * double(iy) +
                               double(g[first + 2]) * double(iz) + double(g[first + 3]);
                    };
                    const double w = row_dot(8);
                    if (!(w > 0.0)) {
                        inside = 0;
                        break;
                    }
                    const double col = row_dot(0) / w, row = row_dot(4) / w;
                    inside = col >= 0.0 && col <= max_col && row >= 0.0 && row <= max_row;
                }
                mask[size_t((iz * n[1] + iy) * n[0] + ix)] = inside;
            }
    return mask;
}

}  // namespace gjp
