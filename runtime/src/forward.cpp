#include "gjp/forward.h"

#include <HalideBuffer.h>

#include <algorithm>
#include <array>
#include <climits>
#include <cmath>
#include <cstdio>
#include <cstring>

#include "gjp/column_shared_blocks.h"
#include "gjp/cuda_driver.h"
#include "gjp/error.h"
#include "gjp/opencl_devices.h"
#include "gjp/scene_analysis.h"
#include "gjp/volume_layout.h"
#include "parallel_for.h"
#include "pipeline_call.h"
#include "volume_copy.h"

namespace gjp {

bool volume_layout_of_argument(const std::string &name, VolumeLayout *layout) {
    for (const VolumeLayout l : {VolumeLayout::z_fastest, VolumeLayout::x_fastest})
        if (name == volume_input_name(l)) {
            *layout = l;
            return true;
        }
    return false;
}

VolumeLayout volume_layout_of(const halide_filter_metadata_t *md) {
    VolumeLayout layout = VolumeLayout::z_fastest;
    for (int i = 0; i < md->num_arguments; i++)
        if (volume_layout_of_argument(md->arguments[i].name, &layout)) return layout;
    throw Error(std::string("pipeline ") + md->name + " has no volume argument ('volume' or 'volume_x_fastest')");
}

Halide::Runtime::Buffer<float> pipeline_volume(const Volume &v, VolumeLayout layout, int extra_low_z,
                                               const AxisOrder &order) {
    const std::array<int64_t, 3> n = order.to_pipeline(v.shape);  // along the pipelines' x, y, z
    const int64_t nx = n[0], ny = n[1], nz = n[2];
    const bool z_fastest = layout == VolumeLayout::z_fastest;
    const int z_extent = int(nz + 2 + extra_low_z), z_min = -1 - extra_low_z;
    Halide::Runtime::Buffer<float> b = z_fastest ? Halide::Runtime::Buffer<float>(z_extent, int(ny + 2), int(nx + 2))
                                                 : Halide::Runtime::Buffer<float>(int(nx + 2), int(ny + 2), z_extent);
    if (z_fastest) b.set_min(z_min, -1, -1);
    else b.set_min(-1, -1, z_min);
    // (std::fill, not Buffer::fill: Halide 14's fill() steps a pointer past
    // the end, which UBSan reports; fixed upstream after 14.)
    std::fill(b.data(), b.data() + b.number_of_elements(), 0.0f);
    if (z_fastest || !order.is_identity()) {
        const detail::VoxelAddressing to =
            z_fastest ? detail::addressing_of_z_fastest(b)
                      : detail::VoxelAddressing{&b(0, 0, 0), {b.dim(0).stride(), b.dim(1).stride(), b.dim(2).stride()}};
        detail::copy_voxels(v.shape, detail::addressing_of(v), detail::in_world_axes(to, order));
    } else {
        // The file layout already: rows of x copied into the bordered buffer.
        detail::parallel_for(nz, [&](int64_t begin, int64_t end) {
            for (int64_t iz = begin; iz < end; iz++)
                for (int64_t iy = 0; iy < ny; iy++)
                    std::memcpy(&b(0, int(iy), int(iz)), &v.data[size_t((iz * ny + iy) * nx)],
                                size_t(nx) * sizeof(float));
        });
    }
    b.set_host_dirty();
    return b;
}

struct ForwardProjector::State {
    const Variant *variant = nullptr;
    AxisOrder order;  // the pipeline's axes (pipeline_axes)
    Halide::Runtime::Buffer<float> volume, geometry, projection;
    float voxel_size[3] = {1, 1, 1};  // along the pipeline's axes, as shape
    std::array<int64_t, 3> shape{};
    Detector detector;
};

namespace {

double padded_volume_bytes(const Scene &scene) {
    const std::array<int64_t, 3> &n = scene.volume.shape;
    return 4.0 * double(n[0] + 2) * double(n[1] + 2) * double(n[2] + 2);
}

double projection_bytes(const Scene &scene) {
    return 4.0 * double(scene.detector.rows) * double(scene.detector.cols) * double(scene.n_angles());
}

}  // namespace

bool needs_large_buffers(const Scene &scene) {
    return padded_volume_bytes(scene) > double(INT32_MAX) || projection_bytes(scene) > double(INT32_MAX);
}

void detail::check_pipeline_fits(const Variant &variant, const Scene &scene) {
    // (The scene in the pipeline's axes: the traits below are the pipeline's.)
    validate_scene(scene);
    if (!cpu_runs_target(variant.target))
        throw Error("variant " + variant.name + " was built for " + variant.target + " (" + to_string(variant.isa) +
                    "), whose instructions this CPU lacks; use a variant of an instruction set it has (gjp info)");
    if (variant.beam != scene.beam)
        throw Error("variant " + variant.name + " projects " + to_string(variant.beam) + " geometry but the scene is " +
                    to_string(scene.beam));
    // Without the large_buffers feature Halide indexes each buffer with 32-bit
    // byte offsets: the padded volume and the projection stack must stay under 2 GiB.
    const std::array<int64_t, 3> &n = scene.volume.shape;
    const double padded_bytes = padded_volume_bytes(scene), output_bytes = projection_bytes(scene);
    if (!has_large_buffers(variant) && needs_large_buffers(scene)) {
        char text[400];
        std::snprintf(text, sizeof text,
                      "volume %lldx%lldx%lld (%.2f GiB with its border) or projection stack (%.2f GiB) too large "
                      "for variant %s: it was built without large_buffers and indexes at most 2 GiB per buffer",
                      (long long)n[0], (long long)n[1], (long long)n[2], padded_bytes / double(1 << 30),
                      output_bytes / double(1 << 30), variant.name.c_str());
        throw Error(text);
    }
    if (scene.detector.rows > INT_MAX || scene.detector.cols > INT_MAX || scene.n_angles() > INT_MAX ||
        n[0] + 2 > INT_MAX || n[1] + 2 > INT_MAX || n[2] + 2 > INT_MAX)
        throw Error("a volume or detector extent does not fit in 32 bits");
    // The scene's own rays, looked at once, where the variant's form or its
    // left-out driving axes ask for them.
    const bool every_axis = variant.may_drive[0] && variant.may_drive[1] && variant.may_drive[2];
    const SceneTraits traits =
        variant.form != Form::generic || !every_axis ? analyse_scene(scene, AxisOrder{}) : SceneTraits{};
    if (variant.form != Form::generic) {
        if (!variant_can_run(variant, traits) && variant.model == Model::voxel_driven)
            throw Error("variant " + variant.name + " (" + to_string(variant.form) +
                        " form) cannot run this scene: its voxel lines along the rotation axis do not each project "
                        "into one detector column (the detector's columns are not parallel to a volume axis in "
                        "every view); use the generic variant");
        if (!variant_can_run(variant, traits)) {
            char slope[160];
            std::snprintf(slope, sizeof slope, "z moves up to %.3g voxel per sampling plane (the form allows %.3g)",
                          traits.largest_z_increment, column_shared_z_increment_limit(variant.plane_block));
            throw Error("variant " + variant.name + " (" + to_string(variant.form) +
                        " form) cannot run this scene: its detector rows do not step along one volume axis, "
                        "that axis drives some ray, or " +
                        slope + "; use the generic variant");
        }
    }
    if (!every_axis) {
        for (int k = 0; k < 3; k++)
            if (traits.drives[size_t(k)] && !variant.may_drive[size_t(k)])
                throw Error(std::string("variant ") + variant.name + " was compiled without driving axis " + "xyz"[k] +
                            ", but " + "xyz"[k] + " drives some ray of this scene; compile it for this scene");
    }
    if (variant.backend == Backend::opencl) require_opencl();
    if (variant.backend == Backend::cuda) require_cuda(variant.name);
}

namespace {

void check_is_forward(const Variant &variant) {
    if (variant.direction != Direction::forward)
        throw Error("variant " + variant.name + " is a " + to_string(variant.direction) +
                    " projector, not a forward one");
}

}  // namespace

void check_variant_fits(const Variant &variant, const Scene &scene) {
    check_is_forward(variant);
    detail::check_pipeline_fits(variant, relabel_axes(scene, pipeline_axes(scene)));
}

ForwardProjector::ForwardProjector(const Variant &variant, const Scene &scene, const Volume &volume)
    : ForwardProjector(variant, scene, volume, pipeline_axes(scene)) {}

ForwardProjector::ForwardProjector(const Variant &variant, const Scene &scene, const Volume &volume,
                                   const AxisOrder &order)
    : state_(new State) {
    check_is_forward(variant);
    const Scene pipeline_scene = relabel_axes(scene, order);
    detail::check_pipeline_fits(variant, pipeline_scene);
    for (int k = 0; k < 3; k++)
        if (volume.shape[k] != scene.volume.shape[k])
            throw Error("volume shape " + std::to_string(volume.shape[0]) + "x" + std::to_string(volume.shape[1]) +
                        "x" + std::to_string(volume.shape[2]) + " does not match the scene's volume shape " +
                        std::to_string(scene.volume.shape[0]) + "x" + std::to_string(scene.volume.shape[1]) + "x" +
                        std::to_string(scene.volume.shape[2]));
    if (int64_t(volume.data.size()) != volume.voxels())
        throw Error("volume holds " + std::to_string(volume.data.size()) + " values, its shape needs " +
                    std::to_string(volume.voxels()));
    state_->variant = &variant;
    state_->order = order;
    state_->volume = pipeline_volume(volume, volume_layout_of(variant.metadata()),
                                     variant.form == Form::column_shared ? column_shared_low_z_margin : 0, order);
    state_->geometry = detail::geometry_buffer(pipeline_scene);
    state_->projection =
        Halide::Runtime::Buffer<float>(int(scene.detector.cols), int(scene.detector.rows), int(scene.n_angles()));
    for (int k = 0; k < 3; k++) state_->voxel_size[k] = float(pipeline_scene.volume.spacing[k]);
    state_->shape = pipeline_scene.volume.shape;
    state_->detector = scene.detector;
}

ForwardProjector::~ForwardProjector() {
    state_->volume.device_free();
    state_->geometry.device_free();
    state_->projection.device_free();
}

void ForwardProjector::run() {
    // The volume under the name of the pipeline's layout (volume_layout.h).
    detail::call_variant(*state_->variant, {{"volume", state_->volume.raw_buffer()},
                                            {"volume_x_fastest", state_->volume.raw_buffer()},
                                            {"geometry", state_->geometry.raw_buffer()},
                                            {"projection", state_->projection.raw_buffer()},
                                            {"voxel_size_x", &state_->voxel_size[0]},
                                            {"voxel_size_y", &state_->voxel_size[1]},
                                            {"voxel_size_z", &state_->voxel_size[2]}});
    state_->projection.device_sync();
}

Projections ForwardProjector::result() const {
    state_->projection.copy_to_host();
    const Halide::Runtime::Buffer<float> &p = state_->projection;
    Projections out(p.dim(2).extent(), p.dim(1).extent(), p.dim(0).extent());
    std::memcpy(out.data.data(), p.data(), out.data.size() * sizeof(float));
    return out;
}

Projections forward(const Volume &volume, const Scene &scene, const Variant &variant) {
    ForwardProjector projector(variant, scene, volume);
    projector.run();
    return projector.result();
}

}  // namespace gjp
