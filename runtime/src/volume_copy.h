#pragma once
// Copies between the file layout (Volume: x fastest) and the pipelines'
// z-fastest buffers. Each side strides by a whole plane along the other's
// fastest axis, so a voxel-by-voxel copy touches a new page per voxel: at
// S256 the two copies of a SART update took a quarter of its time. Tiles of
// 16 x 16 voxels in (x, z) use every cache line they touch, on both sides.
#include <HalideBuffer.h>

#include <algorithm>
#include <cstdint>

#include "gjp/arrays.h"
#include "gjp/scene.h"
#include "parallel_for.h"

namespace gjp::detail {

// Where voxel (0, 0, 0) of a buffer lies and its strides (in floats) along x, y, z.
struct VoxelAddressing {
    float *origin;
    int64_t stride[3];
};

// Memory in the file layout (x fastest, then y, then z) of `shape`; read
// through from a const Volume, written through from one the caller owns.
inline VoxelAddressing addressing_of_file_layout(const float *data, const std::array<int64_t, 3> &shape) {
    return {const_cast<float *>(data), {1, shape[0], shape[0] * shape[1]}};
}
inline VoxelAddressing addressing_of(const Volume &v) {
    return addressing_of_file_layout(v.data.data(), v.shape);
}

// A pipeline buffer (z, y, x), z fastest; its min may be below 0 (a border).
inline VoxelAddressing addressing_of_z_fastest(const Halide::Runtime::Buffer<float> &b) {
    float *origin = const_cast<float *>(&b(0, 0, 0));
    return {origin, {b.dim(2).stride(), b.dim(1).stride(), b.dim(0).stride()}};
}

// A pipeline buffer's addressing (strides along the pipelines' x, y, z)
// along the world axes instead: pipeline axis k is world axis order.world[k].
inline VoxelAddressing in_world_axes(const VoxelAddressing &pipeline, const AxisOrder &order) {
    const std::array<int64_t, 3> stride =
        order.to_world(std::array<int64_t, 3>{pipeline.stride[0], pipeline.stride[1], pipeline.stride[2]});
    return {pipeline.origin, {stride[0], stride[1], stride[2]}};
}

// to(ix, iy, iz) = from(ix, iy, iz) over a volume of `shape` voxels, in
// parallel over y (each y a task's worth: a plane of work). Within a plane, a
// band of 16 z values is walked across all of x: the band's 16 rows of the
// x-fastest side are read along their length, each z-fastest line takes 16
// neighbouring floats, and the band stays in L2. Measured on the AMD EPYC
// Zen 4 VM, file layout to pipeline layout, S512 / 1024^3: 0.73 / 6.8 s with
// x tiles walked across all of z in one task (ny / 1024 chunks); 0.42 /
// 4.0 s in two tasks; 0.21 / 2.5 s in this order.
inline void copy_voxels(const std::array<int64_t, 3> &shape, const VoxelAddressing &from, const VoxelAddressing &to) {
    constexpr int64_t tile = 16;
    const int64_t nx = shape[0], ny = shape[1], nz = shape[2];
    parallel_for(
        ny,
        [&](int64_t begin, int64_t end) {
            for (int64_t iy = begin; iy < end; iy++)
                for (int64_t z0 = 0; z0 < nz; z0 += tile)
                    for (int64_t x0 = 0; x0 < nx; x0 += tile)
                        for (int64_t iz = z0; iz < std::min(nz, z0 + tile); iz++)
                            for (int64_t ix = x0; ix < std::min(nx, x0 + tile); ix++)
                                to.origin[ix * to.stride[0] + iy * to.stride[1] + iz * to.stride[2]] =
                                    from.origin[ix * from.stride[0] + iy * from.stride[1] + iz * from.stride[2]];
        },
        /*grain=*/1);
}

// The volume (world axes) out of a pipeline's z-fastest output buffer.
inline Volume volume_from_z_fastest(const Halide::Runtime::Buffer<float> &b, const AxisOrder &order = {}) {
    Volume out(order.to_world(std::array<int64_t, 3>{b.dim(2).extent(), b.dim(1).extent(), b.dim(0).extent()}));
    copy_voxels(out.shape, in_world_axes(addressing_of_z_fastest(b), order), addressing_of(out));
    return out;
}

}  // namespace gjp::detail
