#include "gjp/backward.h"

#include <HalideBuffer.h>

#include <cstring>

#include "gjp/error.h"
#include "gjp/scene_analysis.h"
#include "parallel_for.h"
#include "pipeline_call.h"
#include "volume_copy.h"

namespace gjp {

namespace {

void check_is_backward(const Variant &variant) {
    if (variant.direction != Direction::backward)
        throw Error("variant " + variant.name + " is a forward projector, not a backprojector");
}

}  // namespace

void check_backprojector_fits(const Variant &variant, const Scene &scene) {
    check_is_backward(variant);
    detail::check_pipeline_fits(variant, relabel_axes(scene, pipeline_axes(scene)));
}

struct BackProjector::State {
    const Variant *variant = nullptr;
    AxisOrder order;  // the pipeline's axes (pipeline_axes); shape and voxel_size along them
    Halide::Runtime::Buffer<float> projection, geometry;
    std::vector<float> voxels;              // the output's host memory (z fastest) ...
    Halide::Runtime::Buffer<float> volume;  // ... under the pipeline's buffer
    int shape[3] = {0, 0, 0};
    float voxel_size[3] = {1, 1, 1};
};

BackProjector::BackProjector(const Variant &variant, const Scene &scene, const Projections &projections)
    : BackProjector(variant, scene, projections, pipeline_axes(scene)) {}

BackProjector::BackProjector(const Variant &variant, const Scene &world_scene, const Projections &projections,
                             const AxisOrder &order)
    : state_(new State) {
    check_is_backward(variant);
    const Scene scene = relabel_axes(world_scene, order);
    detail::check_pipeline_fits(variant, scene);
    state_->variant = &variant;
    state_->order = order;
    state_->projection =
        Halide::Runtime::Buffer<float>(int(scene.detector.cols), int(scene.detector.rows), int(scene.n_angles()));
    set_projections(projections);
    state_->geometry = detail::geometry_buffer(scene);
    for (int k = 0; k < 3; k++) {
        state_->shape[k] = int(scene.volume.shape[k]);
        state_->voxel_size[k] = float(scene.volume.spacing[k]);
    }
    state_->voxels.resize(size_t(scene.volume.shape[0] * scene.volume.shape[1] * scene.volume.shape[2]));
    state_->volume =
        Halide::Runtime::Buffer<float>(state_->voxels.data(), state_->shape[2], state_->shape[1], state_->shape[0]);
}

BackProjector::~BackProjector() {
    state_->projection.device_free();
    state_->geometry.device_free();
    state_->volume.device_free();
}

void BackProjector::set_projections(const Projections &projections) {
    Halide::Runtime::Buffer<float> &p = state_->projection;
    if (projections.n_angles != p.dim(2).extent() || projections.rows != p.dim(1).extent() ||
        projections.cols != p.dim(0).extent())
        throw Error("projections " + std::to_string(projections.n_angles) + "x" + std::to_string(projections.rows) +
                    "x" + std::to_string(projections.cols) + " (angles x rows x cols) do not match the scene's " +
                    std::to_string(p.dim(2).extent()) + "x" + std::to_string(p.dim(1).extent()) + "x" +
                    std::to_string(p.dim(0).extent()));
    if (projections.data.size() != size_t(p.number_of_elements()))
        throw Error("projections hold " + std::to_string(projections.data.size()) + " values, their shape needs " +
                    std::to_string(p.number_of_elements()));
    p.copy_to_host();  // keep the host copy authoritative before overwriting it
    std::memcpy(p.data(), projections.data.data(), projections.data.size() * sizeof(float));
    p.set_host_dirty();
}

void BackProjector::run() {
    detail::call_variant(*state_->variant, {{"projection", state_->projection.raw_buffer()},
                                            {"geometry", state_->geometry.raw_buffer()},
                                            {"volume", state_->volume.raw_buffer()},
                                            {"voxel_size_x", &state_->voxel_size[0]},
                                            {"voxel_size_y", &state_->voxel_size[1]},
                                            {"voxel_size_z", &state_->voxel_size[2]},
                                            {"nx", &state_->shape[0]},
                                            {"ny", &state_->shape[1]},
                                            {"nz", &state_->shape[2]}});
    state_->volume.device_sync();
}

Volume BackProjector::result() const {
    state_->volume.copy_to_host();
    return detail::volume_from_z_fastest(state_->volume, state_->order);
}

Volume backward(const Projections &projections, const Scene &scene, const Variant &variant) {
    BackProjector projector(variant, scene, projections);
    projector.run();
    return projector.result();
}

}  // namespace gjp
