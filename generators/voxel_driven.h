#pragma once
// The voxel-driven backprojector: for each voxel and projection, the voxel
// centre is projected onto the detector, the projection is interpolated
// bilinearly there (zero outside the detector) and weighted by the cone-beam
// distance weight, and the products are summed over the projections. A
// gather: every voxel is written once, so no atomics are needed. It is not
// the transpose of a ray-driven projector; FDK-type methods use it.
#include "Halide.h"

namespace gjp {

// The per-projection table prepared in double by the runtime
// (runtime/src/voxel_driven.cpp), in voxel-grid units (voxel centres at
// integer (x, y, z)); four rows of four: dot each with (x, y, z, 1).
namespace voxel_geometry {
constexpr int col_h = 0;      // col * w
constexpr int row_h = 4;      // row * w
constexpr int w = 8;          // the homogeneous coordinate (1 for parallel beams)
constexpr int distance = 12;  // U / SOD: voxel depth along the central ray over the centre's
constexpr int size = 16;
}  // namespace voxel_geometry

struct VoxelDrivenFuncs {
    Halide::Var z{"z"}, y{"y"}, x{"x"};
    Halide::Func detector_point{"detector_point"};  // (col, row, weight) of voxel (z, y, x) in view k
    Halide::Func backprojection{"backprojection"};  // volume(z, y, x): the sum over the views
    // projection_value(col, row, angle): the projections with their zero
    // exterior, as the interpolation reads them (a Func of its own, so that a
    // schedule may store a bordered copy in another order).
    Halide::Func projection_value{"projection_value"};
    Halide::Var col{"col"}, row{"row"}, angle{"angle"};
    Halide::RDom view;
};

// projection(col, row, angle); geometry(16, angle).
inline VoxelDrivenFuncs define_voxel_driven_backward(const Halide::Func &projection, Halide::Expr cols,
                                                     Halide::Expr rows, Halide::Expr n_angles,
                                                     const Halide::Func &geometry) {
    using namespace Halide;
    namespace vg = voxel_geometry;
    VoxelDrivenFuncs f;
    f.view = RDom(0, n_angles, "view");
    Var k("k");
    Expr gx = cast<float>(f.x), gy = cast<float>(f.y), gz = cast<float>(f.z);
    auto row_dot = [&](int first) {
        return geometry(first, k) * gx + geometry(first + 1, k) * gy + geometry(first + 2, k) * gz +
               geometry(first + 3, k);
    };
    Expr w = row_dot(vg::w);
    Expr distance = row_dot(vg::distance);
    // A voxel on or behind the source's plane projects nowhere.
    Expr in_front = w > 1e-6f && distance > 1e-6f;
    Expr safe_w = select(in_front, w, 1.0f);
    Expr col = row_dot(vg::col_h) / safe_w, row = row_dot(vg::row_h) / safe_w;
    Expr weight = select(in_front, 1.0f / (distance * distance), 0.0f);
    f.detector_point(f.z, f.y, f.x, k) = Tuple(col, row, weight);

    f.projection_value(f.col, f.row, f.angle) = BoundaryConditions::constant_exterior(
        projection, 0.0f, {{0, cols}, {0, rows}, {0, n_angles}})(f.col, f.row, f.angle);
    const Func &bounded = f.projection_value;
    Expr c = f.detector_point(f.z, f.y, f.x, f.view)[0], r = f.detector_point(f.z, f.y, f.x, f.view)[1];
    Expr wt = f.detector_point(f.z, f.y, f.x, f.view)[2];
    // Far outside the detector the floor would overflow int32: clamp first
    // (any point beyond one pixel outside reads only the zero exterior).
    c = clamp(c, -2.0f, cast<float>(cols) + 1.0f);
    r = clamp(r, -2.0f, cast<float>(rows) + 1.0f);
    Expr c0f = floor(c), r0f = floor(r);
    Expr fc = c - c0f, fr = r - r0f;
    Expr c0 = cast<int>(c0f), r0 = cast<int>(r0f);
    Expr top = lerp(bounded(c0, r0, f.view), bounded(c0 + 1, r0, f.view), fc);
    Expr bottom = lerp(bounded(c0, r0 + 1, f.view), bounded(c0 + 1, r0 + 1, f.view), fc);
    f.backprojection(f.z, f.y, f.x) = 0.0f;
    f.backprojection(f.z, f.y, f.x) += wt * lerp(top, bottom, fr);
    return f;
}

}  // namespace gjp
