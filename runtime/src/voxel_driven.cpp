#include "gjp/voxel_driven.h"

#include <HalideBuffer.h>

#include <cstring>

#include "gjp/backward.h"
#include "gjp/error.h"
#include "gjp/forward.h"
#include "gjp/scene_analysis.h"
#include "parallel_for.h"
#include "pipeline_call.h"
#include "vec3.h"
#include "volume_copy.h"

namespace gjp {

namespace {

using namespace vec3;

// An affine function of a world point: coefficient . p + constant.
struct Affine {
    Vec3 coefficient;
    double constant;
};

// The same function of grid coordinates g, where p_k = s_k g_k + o_k.
Affine in_grid_units(const Affine &world, const VolumeGrid &grid) {
    Affine out{{0, 0, 0}, world.constant};
    for (int k = 0; k < 3; k++) {
        const double centre = 0.5 * double(grid.shape[k] - 1);
        out.coefficient[k] = world.coefficient[k] * grid.spacing[k];
        out.constant += world.coefficient[k] * (grid.offset[k] - centre * grid.spacing[k]);
    }
    return out;
}

}  // namespace

std::vector<float> voxel_driven_geometry(const Scene &scene) {
    const double half_cols = 0.5 * double(scene.detector.cols - 1), half_rows = 0.5 * double(scene.detector.rows - 1);
    const Vec3 iso = scene.weight_centre ? *scene.weight_centre : scene.volume.offset;
    std::vector<float> out(scene.views.size() * voxel_driven_geometry_row_size, 0.0f);
    for (size_t k = 0; k < scene.views.size(); k++) {
        const GeometryRow &g = scene.views[k];
        const Vec3 first = {g[0], g[1], g[2]}, centre = {g[3], g[4], g[5]};
        const Vec3 u = {g[6], g[7], g[8]}, v = {g[9], g[10], g[11]};
        const Vec3 pixel00 = add(add(centre, u, -half_cols), v, -half_rows);
        const Vec3 normal = cross(u, v);
        // The dual basis of (u, v) in the detector plane: a.u = 1, a.v = 0, ...
        const Vec3 a = scaled(cross(v, normal), 1.0 / dot(u, cross(v, normal)));
        const Vec3 b = scaled(cross(normal, u), 1.0 / dot(v, cross(normal, u)));
        Affine col_h, row_h, w, distance;
        if (scene.beam == BeamKind::cone) {
            const Vec3 &source = first;
            // w(p) = (p - source).normal / (iso - source).normal: 1 at the
            // volume centre; the ray through p meets the detector at
            // source + (magnification / w) (p - source).
            const double depth_iso = dot(add(iso, source, -1.0), normal);
            const double magnification = dot(add(pixel00, source, -1.0), normal) / depth_iso;
            w = {scaled(normal, 1.0 / depth_iso), -dot(source, normal) / depth_iso};
            auto coordinate = [&](const Vec3 &dual) {
                const double at_source = dot(add(source, pixel00, -1.0), dual);
                return Affine{add(scaled(w.coefficient, at_source), dual, magnification),
                              at_source * w.constant - magnification * dot(source, dual)};
            };
            col_h = coordinate(a);
            row_h = coordinate(b);
            const Vec3 axis = normalised(add(centre, source, -1.0));
            const double sod = dot(add(iso, source, -1.0), axis);
            distance = {scaled(axis, 1.0 / sod), -dot(source, axis) / sod};
        } else {
            const Vec3 &ray = first;
            // p + t ray meets the detector plane at t = (pixel00 - p).n / ray.n.
            auto coordinate = [&](const Vec3 &dual) {
                const double along = dot(ray, dual) / dot(ray, normal);
                return Affine{add(dual, normal, -along), -dot(pixel00, dual) + along * dot(pixel00, normal)};
            };
            col_h = coordinate(a);
            row_h = coordinate(b);
            w = {{0, 0, 0}, 1.0};
            distance = w;
        }
        float *row = &out[k * voxel_driven_geometry_row_size];
        int i = 0;
        for (const Affine *f : {&col_h, &row_h, &w, &distance}) {
            const Affine gf = in_grid_units(*f, scene.volume);
            for (int c = 0; c < 3; c++) row[i++] = float(gf.coefficient[c]);
            row[i++] = float(gf.constant);
        }
    }
    return out;
}

struct VoxelDrivenBackprojector::State {
    const Variant *variant = nullptr;
    AxisOrder order;  // the pipeline's axes (pipeline_axes), as the plans take them
    Halide::Runtime::Buffer<float> projection, geometry, volume;
};

VoxelDrivenBackprojector::VoxelDrivenBackprojector(const Variant &variant, const Scene &world_scene,
                                                   const Projections &projections)
    : state_(new State) {
    if (variant.direction != Direction::backward || variant.model != Model::voxel_driven)
        throw Error("variant " + variant.name + " is not a voxel-driven backprojector");
    // In the pipelines' axes, where a circular scan's rotation axis is z and
    // the column-shared form applies (its condition checked there).
    state_->order = pipeline_axes(world_scene);
    const Scene scene = relabel_axes(world_scene, state_->order);
    detail::check_pipeline_fits(variant, scene);
    if (projections.n_angles != scene.n_angles() || projections.rows != scene.detector.rows ||
        projections.cols != scene.detector.cols)
        throw Error("projections of " + std::to_string(projections.n_angles) + "x" + std::to_string(projections.rows) +
                    "x" + std::to_string(projections.cols) + " do not match the scene's " +
                    std::to_string(scene.n_angles()) + "x" + std::to_string(scene.detector.rows) + "x" +
                    std::to_string(scene.detector.cols) + " (projections x rows x cols)");
    if (projections.data.size() != size_t(projections.n_angles * projections.rows * projections.cols))
        throw Error("projection stack holds " + std::to_string(projections.data.size()) + " values, its shape needs " +
                    std::to_string(projections.n_angles * projections.rows * projections.cols));
    state_->variant = &variant;
    state_->projection =
        Halide::Runtime::Buffer<float>(int(projections.cols), int(projections.rows), int(projections.n_angles));
    std::memcpy(state_->projection.data(), projections.data.data(), projections.data.size() * sizeof(float));
    state_->projection.set_host_dirty();
    const std::vector<float> g = voxel_driven_geometry(scene);
    state_->geometry = Halide::Runtime::Buffer<float>(voxel_driven_geometry_row_size, int(scene.n_angles()));
    std::memcpy(state_->geometry.data(), g.data(), g.size() * sizeof(float));
    state_->geometry.set_host_dirty();
    const std::array<int64_t, 3> &n = scene.volume.shape;
    state_->volume = Halide::Runtime::Buffer<float>(int(n[2]), int(n[1]), int(n[0]));
}

VoxelDrivenBackprojector::~VoxelDrivenBackprojector() {
    state_->projection.device_free();
    state_->geometry.device_free();
    state_->volume.device_free();
}

void VoxelDrivenBackprojector::run() {
    detail::call_variant(*state_->variant, {{"projection", state_->projection.raw_buffer()},
                                            {"geometry", state_->geometry.raw_buffer()},
                                            {"volume", state_->volume.raw_buffer()}});
    state_->volume.device_sync();
}

Volume VoxelDrivenBackprojector::result() const {
    state_->volume.copy_to_host();
    return detail::volume_from_z_fastest(state_->volume, state_->order);
}

Volume voxel_driven_backward(const Projections &projections, const Scene &scene, Backend backend) {
    VoxelDrivenBackprojector backprojector(find_variant({Model::voxel_driven, scene, backend, Direction::backward}),
                                           scene, projections);
    backprojector.run();
    return backprojector.result();
}

}  // namespace gjp
