#pragma once
// Operator plans: a forward or backward projection of one scene through one
// compiled variant, prepared once and run on any subset of the scene's views.
//
// A plan validates and analyses the scene once (the variant's limits, its
// form's conditions, OpenCL or CUDA present), prepares the geometry of every
// view once, and then only wraps the caller's memory around each pipeline
// call: no copies of the volume, no allocations per call on the CPU. The CLI,
// gjp bench, the reconstruction methods and embedders use them.
//
// Plans hold volumes in the pipelines' own layout (NativeLayout), where
// iterative methods keep them between calls; Volume (the file layout) is
// converted at the edges.
#include <algorithm>
#include <array>
#include <cstdint>
#include <functional>
#include <memory>
#include <vector>

#include "arrays.h"
#include "registry.h"
#include "scene.h"

namespace gjp {

// The views of a scene a call runs (indices into scene.views, any order; each
// output image follows the order of the list).
using ViewSubset = std::vector<int64_t>;
ViewSubset all_views(int64_t n_angles);

// How plans hold a volume: z fastest along the pipelines' axes (scene.h's
// AxisOrder), inside a zero border of one voxel on every side, with more zero
// planes below z = -1 for the column-shared form (its z tiles start below the
// volume, common/gjp/column_shared_blocks.h). Forward plans read the border
// as the zero exterior; backward plans write the interior only, so a native
// volume that started as zeros keeps a zero border.
struct NativeLayout {
    AxisOrder order;                 // world axis of each pipeline axis
    std::array<int64_t, 3> shape{};  // voxels along the pipelines' x, y, z
    int64_t low_z = 1;               // zero planes below z = 0
    // Planes of the pipelines' x per block; 0: one block, the whole volume.
    // A blocked volume is its blocks one after the other, each a native
    // volume of its own with its own zero border, so that a plan of a
    // block's scene wraps the block's floats as they lie: a volume too large
    // for one pipeline call runs block by block without copies
    // (reconstruction.h's BlockedPair).
    int64_t block_x = 0;

    NativeLayout() = default;
    explicit NativeLayout(const Scene &scene);  // pipeline_axes(scene)
    NativeLayout(const Scene &scene, const AxisOrder &order);

    int64_t extent_z() const { return shape[2] + low_z + 1; }
    int64_t stride_y() const { return extent_z(); }
    int64_t stride_x() const { return extent_z() * (shape[1] + 2); }
    int64_t blocks() const { return block_x > 0 && shape[0] > 0 ? (shape[0] + block_x - 1) / block_x : 1; }
    int64_t block_first_x(int64_t b) const { return block_x > 0 ? b * block_x : 0; }
    // Block b's own (one-block) layout, and where it starts in the volume.
    NativeLayout block(int64_t b) const;
    size_t block_offset(int64_t b) const { return size_t((block_first_x(b) + 2 * b) * stride_x()); }
    // Floats a native volume holds.
    size_t size() const { return size_t((shape[0] + 2 * blocks()) * stride_x()); }
    // Where voxel (x, y, z) of the pipelines' axes lies (-1 .. N on x and y;
    // in a blocked volume, x = -1 is the first block's border plane).
    size_t index(int64_t x, int64_t y, int64_t z) const {
        const int64_t b = block_x > 0 && x > 0 ? std::min(x / block_x, blocks() - 1) : 0;
        return block_offset(b) + size_t((x - block_first_x(b) + 1) * stride_x() + (y + 1) * stride_y() + z + low_z);
    }
    std::vector<float> zeros() const { return std::vector<float>(size(), 0.0f); }
    // Zeroes the border (every float outside the interior; of every block).
    void zero_border(float *native) const;
    // The file layout in and out. Throws Error when the shape is not this one's.
    std::vector<float> from_volume(const Volume &volume) const;
    void from_volume(const Volume &volume, float *native) const;
    Volume to_volume(const float *native) const;
    // The same on raw memory of the file layout (x fastest, then y, then z,
    // the world shape order.to_world(shape)): where a caller's array is it.
    // (native need not be zeroed: every float of it is written.)
    void from_file_layout(const float *volume, float *native) const;
    void to_file_layout(const float *native, float *volume) const;
    // Visits the interior z line by z line: f(native offset of (x, y, 0),
    // dense offset (x * ny + y) * nz, nz), the lines split over the cores.
    // (f must not throw: it runs on Halide's thread pool.)
    void for_each_line(const std::function<void(size_t native, size_t dense, int64_t n)> &f) const;
};

// A band of detector rows: first .. first + count - 1.
struct DetectorRows {
    int64_t first = 0, count = 0;
};

// Throws Error unless `projections` holds n_views images of rows x cols.
void check_projection_stack(const Projections &projections, size_t n_views, int64_t rows, int64_t cols);

// A forward projection plan: y = A x on any subset of the scene's views.
// Safe to call from several threads at once (each call wraps its own
// buffers; calls on GPU backends are serialised).
class ForwardPlan {
public:
    // Throws Error when the variant cannot run the scene (registry.h's
    // limits, the form's conditions, an absent GPU runtime).
    ForwardPlan(const Variant &variant, const Scene &scene);  // pipeline_axes(scene)
    ForwardPlan(const Variant &variant, const Scene &scene, const AxisOrder &order);
    ~ForwardPlan();
    ForwardPlan(const ForwardPlan &) = delete;
    ForwardPlan &operator=(const ForwardPlan &) = delete;

    const Variant &variant() const;
    const Scene &scene() const;          // in world axes, as given
    const NativeLayout &layout() const;  // of the volumes it reads

    // The projections of `views` of a native volume into `out` (views.size()
    // images of rows x cols, column fastest). Throws Error on a view outside
    // the scene.
    void forward(const float *native_volume, const ViewSubset &views, float *out) const;
    // The same for a band of rows only: `out` still holds whole images, and
    // its rows outside the band are left as they are.
    void forward(const float *native_volume, const ViewSubset &views, float *out, const DetectorRows &rows) const;
    // The same from the file layout (converts the volume once per call).
    Projections forward(const Volume &volume, const ViewSubset &views) const;
    Projections forward(const Volume &volume) const;

private:
    struct State;
    std::unique_ptr<State> state_;
};

// A backward projection plan: x = B y on any subset of the views, through a
// matched transpose (B = A^T) or the voxel-driven backprojector.
class BackwardPlan {
public:
    BackwardPlan(const Variant &variant, const Scene &scene);
    BackwardPlan(const Variant &variant, const Scene &scene, const AxisOrder &order);
    ~BackwardPlan();
    BackwardPlan(const BackwardPlan &) = delete;
    BackwardPlan &operator=(const BackwardPlan &) = delete;

    const Variant &variant() const;
    const Scene &scene() const;
    const NativeLayout &layout() const;  // of the volumes it writes

    // The backprojection of `projections` (views.size() images, in the
    // order of `views`) into the interior of a native volume, which it
    // overwrites (the border is left as it is).
    void backward(const float *projections, const ViewSubset &views, float *native_volume) const;
    // The same with the images `image_stride` floats apart (at least rows x
    // cols of the plan's detector): a band of rows of larger images, say.
    void backward(const float *projections, int64_t image_stride, const ViewSubset &views, float *native_volume) const;
    Volume backward(const Projections &projections, const ViewSubset &views) const;
    Volume backward(const Projections &projections) const;

private:
    struct State;
    std::unique_ptr<State> state_;
};

}  // namespace gjp
