#include "gjp/plan.h"

#include <HalideBuffer.h>

#include <cstring>
#include <mutex>

#include "gjp/column_shared_blocks.h"
#include "gjp/error.h"
#include "gjp/forward.h"
#include "gjp/scene_analysis.h"
#include "gjp/volume_layout.h"
#include "gjp/voxel_driven.h"
#include "parallel_for.h"
#include "pipeline_call.h"
#include "volume_copy.h"

namespace gjp {

ViewSubset all_views(int64_t n_angles) {
    ViewSubset v(size_t(std::max<int64_t>(n_angles, 0)));
    for (int64_t k = 0; k < n_angles; k++) v[size_t(k)] = k;
    return v;
}

// ---- the native layout ------------------------------------------------------

NativeLayout::NativeLayout(const Scene &scene) : NativeLayout(scene, pipeline_axes(scene)) {}

NativeLayout::NativeLayout(const Scene &scene, const AxisOrder &order)
    : order(order), shape(order.to_pipeline(scene.volume.shape)), low_z(1 + column_shared_low_z_margin) {}

namespace {

std::string shape_text(const std::array<int64_t, 3> &n) {
    return std::to_string(n[0]) + "x" + std::to_string(n[1]) + "x" + std::to_string(n[2]);
}

void check_shape(const NativeLayout &layout, const Volume &volume) {
    if (layout.order.to_pipeline(volume.shape) != layout.shape || int64_t(volume.data.size()) != volume.voxels())
        throw Error("volume " + shape_text(volume.shape) + " does not match the scene's volume " +
                    shape_text(layout.order.to_world(layout.shape)));
}

// The interior of a native volume, addressed along the world axes.
detail::VoxelAddressing world_addressing(const NativeLayout &layout, const float *native) {
    return detail::in_world_axes(
        {const_cast<float *>(native) + layout.index(0, 0, 0), {layout.stride_x(), layout.stride_y(), 1}}, layout.order);
}

// A native volume's interior as a pipeline buffer (z, y, x) with min 0, or
// with its border for the forward pipelines: min (-low_z, -1, -1), where
// low_z is the layout's for the column-shared form, else 1 (the other forms
// ask for exactly the one-voxel border).
Halide::Runtime::Buffer<float> native_buffer(const NativeLayout &layout, float *native, bool with_border,
                                             bool z_margin = false) {
    const int b = with_border ? 1 : 0;
    const int low_z = with_border ? (z_margin ? int(layout.low_z) : 1) : 0;
    halide_dimension_t dims[3] = {
        {-low_z, int(layout.shape[2]) + low_z + b, 1},
        {-b, int(layout.shape[1]) + 2 * b, int(layout.stride_y())},
        {-b, int(layout.shape[0]) + 2 * b, int(layout.stride_x())},
    };
    float *origin = native + layout.index(0, 0, 0) - low_z - b * (layout.stride_y() + layout.stride_x());
    return Halide::Runtime::Buffer<float>(origin, 3, dims);
}

// n_views images of the scene's detector, `image_stride` floats apart.
Halide::Runtime::Buffer<float> projection_buffer(const Scene &scene, const float *data, int64_t n_views,
                                                 int64_t image_stride) {
    const int64_t cols = scene.detector.cols, rows = scene.detector.rows;
    const halide_dimension_t shape[3] = {{0, int32_t(cols), 1, 0},
                                         {0, int32_t(rows), int32_t(cols), 0},
                                         {0, int32_t(n_views), int32_t(image_stride), 0}};
    return Halide::Runtime::Buffer<float>(const_cast<float *>(data), 3, shape);
}

// Rows first .. first + count - 1 of whole images: the pipelines compute the
// rows of their output's extent, at their own coordinates.
Halide::Runtime::Buffer<float> projection_rows_buffer(const Scene &scene, const float *data, int64_t n_views,
                                                      const DetectorRows &rows) {
    const int64_t cols = scene.detector.cols, all_rows = scene.detector.rows;
    if (rows.first < 0 || rows.count < 1 || rows.first + rows.count > all_rows)
        throw Error("detector rows " + std::to_string(rows.first) + " .. " +
                    std::to_string(rows.first + rows.count - 1) + " are not within the detector's " +
                    std::to_string(all_rows) + " rows");
    const halide_dimension_t shape[3] = {{0, int32_t(cols), 1, 0},
                                         {int32_t(rows.first), int32_t(rows.count), int32_t(cols), 0},
                                         {0, int32_t(n_views), int32_t(cols * all_rows), 0}};
    return Halide::Runtime::Buffer<float>(const_cast<float *>(data) + rows.first * cols, 3, shape);
}

// The geometry rows of `views` out of those of all views (row_size floats each).
Halide::Runtime::Buffer<float> geometry_of(const std::vector<float> &all, int row_size, const ViewSubset &views,
                                           int64_t n_angles) {
    Halide::Runtime::Buffer<float> g(row_size, int(views.size()));
    for (size_t i = 0; i < views.size(); i++) {
        const int64_t k = views[i];
        if (k < 0 || k >= n_angles)
            throw Error("view " + std::to_string(k) + " is not in the scene's " + std::to_string(n_angles) + " views");
        std::memcpy(&g(0, int(i)), &all[size_t(k) * size_t(row_size)], size_t(row_size) * sizeof(float));
    }
    g.set_host_dirty();
    return g;
}

// Serialises calls that share device state (GPU backends); CPU calls share
// nothing and run at once.
std::unique_lock<std::mutex> device_lock(const Variant &v, std::mutex &m) {
    return v.backend == Backend::cpu ? std::unique_lock<std::mutex>(m, std::defer_lock)
                                     : std::unique_lock<std::mutex>(m);
}

}  // namespace

std::vector<float> NativeLayout::from_volume(const Volume &volume) const {
    check_shape(*this, volume);
    std::vector<float> native(size());
    from_file_layout(volume.data.data(), native.data());
    return native;
}

void NativeLayout::from_volume(const Volume &volume, float *native) const {
    check_shape(*this, volume);
    from_file_layout(volume.data.data(), native);
}

Volume NativeLayout::to_volume(const float *native) const {
    Volume v(order.to_world(shape));
    to_file_layout(native, v.data.data());
    return v;
}

NativeLayout NativeLayout::block(int64_t b) const {
    if (b < 0 || b >= blocks())
        throw Error("block " + std::to_string(b) + " is not one of the volume's " + std::to_string(blocks()));
    NativeLayout one = *this;
    one.block_x = 0;
    if (block_x > 0) one.shape[0] = std::min(shape[0], block_first_x(b + 1)) - block_first_x(b);
    return one;
}

namespace {

// Calls f(block layout, where its first voxel lies in a file-layout volume,
// where its floats start) per block: the blocks are consecutive planes of
// the pipelines' x, which is world axis order.world[0].
template <class F>
void for_each_block(const NativeLayout &layout, const F &f) {
    const std::array<int64_t, 3> world = layout.order.to_world(layout.shape);
    const int64_t axis = layout.order.world[0];
    const int64_t stride = axis == 0 ? 1 : axis == 1 ? world[0] : world[0] * world[1];
    for (int64_t b = 0; b < layout.blocks(); b++)
        f(layout.block(b), size_t(layout.block_first_x(b) * stride), layout.block_offset(b));
}

}  // namespace

void NativeLayout::from_file_layout(const float *volume, float *native) const {
    const std::array<int64_t, 3> whole = order.to_world(shape);
    for_each_block(*this, [&](const NativeLayout &b, size_t file, size_t at) {
        b.zero_border(native + at);
        detail::copy_voxels(order.to_world(b.shape), detail::addressing_of_file_layout(volume + file, whole),
                            world_addressing(b, native + at));
    });
}

void NativeLayout::zero_border(float *native) const {
    if (blocks() > 1) {
        for (int64_t b = 0; b < blocks(); b++) block(b).zero_border(native + block_offset(b));
        return;
    }
    // The x = -1 and x = N blocks whole; inside them, the y = -1 and y = N
    // lines whole and each line's planes below z = 0 and at z = N.
    const int64_t nx = shape[0], ny = shape[1], nz = shape[2];
    std::fill_n(native, size_t(stride_x()), 0.0f);
    std::fill_n(native + size_t((nx + 1) * stride_x()), size_t(stride_x()), 0.0f);
    detail::parallel_for(
        nx,
        [&](int64_t begin, int64_t end) {
            for (int64_t x = begin; x < end; x++) {
                float *block = native + size_t((x + 1) * stride_x());
                std::fill_n(block, size_t(stride_y()), 0.0f);
                std::fill_n(block + size_t((ny + 1) * stride_y()), size_t(stride_y()), 0.0f);
                for (int64_t y = 0; y < ny; y++) {
                    float *line = block + size_t((y + 1) * stride_y());
                    std::fill_n(line, size_t(low_z), 0.0f);
                    line[low_z + nz] = 0.0f;
                }
            }
        },
        /*grain=*/1);
}

void NativeLayout::to_file_layout(const float *native, float *volume) const {
    const std::array<int64_t, 3> whole = order.to_world(shape);
    for_each_block(*this, [&](const NativeLayout &b, size_t file, size_t at) {
        detail::copy_voxels(order.to_world(b.shape), world_addressing(b, native + at),
                            detail::addressing_of_file_layout(volume + file, whole));
    });
}

void NativeLayout::for_each_line(const std::function<void(size_t, size_t, int64_t)> &f) const {
    const int64_t nx = shape[0], ny = shape[1], nz = shape[2];
    detail::parallel_for(nx * ny, [&](int64_t begin, int64_t end) {
        for (int64_t line = begin; line < end; line++) f(index(line / ny, line % ny, 0), size_t(line) * size_t(nz), nz);
    });
}

// ---- what both plans hold and how they call ---------------------------------

namespace {

// A variant checked against a scene in the pipelines' axes, with every view's
// geometry rows (the GJP ray families, or the voxel-driven table).
struct PlanState {
    const Variant *variant = nullptr;
    Scene scene;  // world axes, as given
    NativeLayout layout;
    std::vector<float> geometry;
    int geometry_row_size = 0;
    float voxel_size[3] = {1, 1, 1};  // along the pipelines' axes
    mutable std::mutex device;

    PlanState(const Variant &v, const Scene &world, const AxisOrder &order, Direction direction, const char *refusal)
        : variant(&v), scene(world), layout(world, order) {
        if (v.direction != direction)
            throw Error("variant " + v.name + " is a " + to_string(v.direction) + " projector, " + refusal);
        const Scene pipeline_scene = relabel_axes(world, order);
        detail::check_pipeline_fits(v, pipeline_scene);
        // The voxel-driven pipeline takes its own table (voxel_driven.h), here
        // in the pipelines' axes too, so that it writes native volumes as well.
        const bool voxel_driven = v.model == Model::voxel_driven;
        geometry = voxel_driven ? voxel_driven_geometry(pipeline_scene) : pipeline_geometry(pipeline_scene);
        geometry_row_size = voxel_driven ? voxel_driven_geometry_row_size : pipeline_geometry_row_size();
        for (int k = 0; k < 3; k++) voxel_size[k] = float(pipeline_scene.volume.spacing[k]);
    }

    // Calls the variant on `views` (each argument found by name: a pipeline
    // takes the ones it has), copies `output` back, and frees every device
    // copy the call made, also when it fails.
    void run(const ViewSubset &views, Halide::Runtime::Buffer<float> &volume,
             Halide::Runtime::Buffer<float> &projection, Halide::Runtime::Buffer<float> &output) const {
        Halide::Runtime::Buffer<float> g = geometry_of(geometry, geometry_row_size, views, scene.n_angles());
        const auto lock = device_lock(*variant, device);
        float size[3] = {voxel_size[0], voxel_size[1], voxel_size[2]};
        int shape[3] = {int(layout.shape[0]), int(layout.shape[1]), int(layout.shape[2])};
        auto release = [&] {
            projection.device_free();
            g.device_free();
            volume.device_free();
        };
        try {
            detail::call_variant(*variant, {{"volume", volume.raw_buffer()},
                                            {"volume_x_fastest", volume.raw_buffer()},
                                            {"geometry", g.raw_buffer()},
                                            {"projection", projection.raw_buffer()},
                                            {"voxel_size_x", &size[0]},
                                            {"voxel_size_y", &size[1]},
                                            {"voxel_size_z", &size[2]},
                                            {"nx", &shape[0]},
                                            {"ny", &shape[1]},
                                            {"nz", &shape[2]}});
            output.copy_to_host();
        } catch (...) {
            release();
            throw;
        }
        release();
    }
};

}  // namespace

// ---- forward ------------------------------------------------------------------

struct ForwardPlan::State : PlanState {
    using PlanState::PlanState;
    VolumeLayout volume_layout = VolumeLayout::z_fastest;
};

ForwardPlan::ForwardPlan(const Variant &variant, const Scene &scene)
    : ForwardPlan(variant, scene, pipeline_axes(scene)) {}

ForwardPlan::ForwardPlan(const Variant &variant, const Scene &scene, const AxisOrder &order)
    : state_(new State(variant, scene, order, Direction::forward, "not a forward one")) {
    state_->volume_layout = volume_layout_of(variant.metadata());
}

ForwardPlan::~ForwardPlan() = default;
const Variant &ForwardPlan::variant() const {
    return *state_->variant;
}
const Scene &ForwardPlan::scene() const {
    return state_->scene;
}
const NativeLayout &ForwardPlan::layout() const {
    return state_->layout;
}

void ForwardPlan::forward(const float *native_volume, const ViewSubset &views, float *out) const {
    forward(native_volume, views, out, {0, state_->scene.detector.rows});
}

void ForwardPlan::forward(const float *native_volume, const ViewSubset &views, float *out,
                          const DetectorRows &rows) const {
    const State &s = *state_;
    if (views.empty()) return;
    Halide::Runtime::Buffer<float> projection = projection_rows_buffer(s.scene, out, int64_t(views.size()), rows);
    Halide::Runtime::Buffer<float> volume;
    if (s.volume_layout == VolumeLayout::z_fastest) {
        volume = native_buffer(s.layout, const_cast<float *>(native_volume), /*with_border=*/true,
                               /*z_margin=*/s.variant->form == Form::column_shared);
    } else {
        // A tuning experiment's x-fastest pipeline: its own bordered copy.
        volume = pipeline_volume(s.layout.to_volume(native_volume), s.volume_layout, 0, s.layout.order);
    }
    volume.set_host_dirty();
    s.run(views, volume, projection, projection);
}

Projections ForwardPlan::forward(const Volume &volume, const ViewSubset &views) const {
    const std::vector<float> native = state_->layout.from_volume(volume);
    Projections out(int64_t(views.size()), state_->scene.detector.rows, state_->scene.detector.cols);
    forward(native.data(), views, out.data.data());
    return out;
}

Projections ForwardPlan::forward(const Volume &volume) const {
    return forward(volume, all_views(state_->scene.n_angles()));
}

// ---- backward -----------------------------------------------------------------

struct BackwardPlan::State : PlanState {
    using PlanState::PlanState;
};

BackwardPlan::BackwardPlan(const Variant &variant, const Scene &scene)
    : BackwardPlan(variant, scene, pipeline_axes(scene)) {}

BackwardPlan::BackwardPlan(const Variant &variant, const Scene &scene, const AxisOrder &order)
    : state_(new State(variant, scene, order, Direction::backward, "not a backprojector")) {}

BackwardPlan::~BackwardPlan() = default;
const Variant &BackwardPlan::variant() const {
    return *state_->variant;
}
const Scene &BackwardPlan::scene() const {
    return state_->scene;
}
const NativeLayout &BackwardPlan::layout() const {
    return state_->layout;
}

void BackwardPlan::backward(const float *projections, const ViewSubset &views, float *native_volume) const {
    backward(projections, state_->scene.detector.rows * state_->scene.detector.cols, views, native_volume);
}

void BackwardPlan::backward(const float *projections, int64_t image_stride, const ViewSubset &views,
                            float *native_volume) const {
    const State &s = *state_;
    const int64_t rows = s.scene.detector.rows, cols = s.scene.detector.cols;
    if (image_stride < rows * cols)
        throw Error("images " + std::to_string(image_stride) + " floats apart overlap the detector's " +
                    std::to_string(rows) + "x" + std::to_string(cols) + " pixels");
    if (views.empty()) {
        s.layout.for_each_line(
            [&](size_t native, size_t, int64_t n) { std::fill_n(native_volume + native, size_t(n), 0.0f); });
        return;
    }
    Halide::Runtime::Buffer<float> volume = native_buffer(s.layout, native_volume, /*with_border=*/false);
    Halide::Runtime::Buffer<float> projection =
        projection_buffer(s.scene, projections, int64_t(views.size()), image_stride);
    projection.set_host_dirty();
    s.run(views, volume, projection, volume);
}

void check_projection_stack(const Projections &p, size_t n_views, int64_t rows, int64_t cols) {
    if (p.n_angles != int64_t(n_views) || p.rows != rows || p.cols != cols ||
        p.data.size() != size_t(p.n_angles * p.rows * p.cols))
        throw Error("projections " + std::to_string(p.n_angles) + "x" + std::to_string(p.rows) + "x" +
                    std::to_string(p.cols) + " (angles x rows x cols, " + std::to_string(p.data.size()) +
                    " values) do not match " + std::to_string(n_views) + " views of the scene's " +
                    std::to_string(rows) + "x" + std::to_string(cols) + " detector");
}

Volume BackwardPlan::backward(const Projections &projections, const ViewSubset &views) const {
    check_projection_stack(projections, views.size(), state_->scene.detector.rows, state_->scene.detector.cols);
    std::vector<float> native = state_->layout.zeros();
    backward(projections.data.data(), views, native.data());
    return state_->layout.to_volume(native.data());
}

Volume BackwardPlan::backward(const Projections &projections) const {
    return backward(projections, all_views(state_->scene.n_angles()));
}

}  // namespace gjp
