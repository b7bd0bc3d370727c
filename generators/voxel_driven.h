#pragma once
// The voxel-driven backprojector: for each voxel and projection, the voxel
// centre is projected onto the detector, the projection is interpolated
// bilinearly there (zero outside the detector) and weighted by the cone-beam
// distance weight, and the products are summed over the projections. A
// gather: every voxel is written once, so no atomics are needed. It is not
// the transpose of a ray-driven projector; FDK-type methods use it.
#include "Halide.h"
#include "gjp/voxel_geometry.h"

namespace gjp {

struct VoxelDrivenFuncs {
    Halide::Var z{"z"}, y{"y"}, x{"x"};
    Halide::Func detector_point{"detector_point"};  // (col, row, weight) of voxel (z, y, x) in view k
    Halide::Func backprojection{"backprojection"};  // volume(z, y, x): the sum over the views
    // projection_value(col, row, angle): the projections with their zero
    // exterior, as the interpolation reads them (a Func of its own, so that a
    // schedule may store a bordered copy in another order).
    Halide::Func projection_value{"projection_value"};
    // The column-shared form's: per voxel line (y, x) and view, its two
    // detector columns interpolated into one line along the rows.
    Halide::Func column_line{"column_line"};
    Halide::Func column_line_next{"column_line_next"};
    // ... and each line's row and distance, affine in z: (row at z = 0, its
    // slope, distance at z = 0, its slope).
    Halide::Func line_rows{"line_rows"};
    Halide::Var col{"col"}, row{"row"}, angle{"angle"};
    Halide::RDom view;
};

// projection(col, row, angle); geometry(16, angle). With column_shared (CPU),
// for scenes where every voxel line along z projects into one detector
// column, at varying rows: the z terms of col * w and w vanish (a circular
// scan about the pipelines' z, or any scan whose detector columns stay
// parallel to it; the runtime checks, scene_analysis.h). The interpolation
// between the column's two neighbours, the same for all of a line's voxels,
// is then done once per line and view, densely along the detector rows
// (column_line), and each voxel reads the two rows around its own: two reads
// per voxel instead of four, with the same weights and sums.
inline VoxelDrivenFuncs define_voxel_driven_backward(const Halide::Func &projection, Halide::Expr cols,
                                                     Halide::Expr rows, Halide::Expr n_angles,
                                                     const Halide::Func &geometry, bool column_shared = false) {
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
    // Far outside the detector the floor would overflow int32: clamp first
    // (any point beyond one pixel outside reads only the zero exterior).
    auto detector_neighbour = [](Expr coordinate, Expr extent) {
        Expr c = clamp(coordinate, -2.0f, cast<float>(extent) + 1.0f);
        Expr below = floor(c);
        return std::make_pair(cast<int>(below), c - below);
    };
    f.backprojection(f.z, f.y, f.x) = 0.0f;
    if (column_shared) {
        // The line's column: row_dot without its z term, zero in this form's
        // scenes, so every voxel of the line has this value.
        auto line_dot = [&](int first) {
            return geometry(first, k) * gx + geometry(first + 1, k) * gy + geometry(first + 3, k);
        };
        Expr line_w = line_dot(vg::w);
        Expr safe_line_w = select(line_w > 1e-6f, line_w, 1.0f);
        auto [c0, fc] = detector_neighbour(line_dot(vg::col_h) / safe_line_w, cols);
        f.column_line(f.row, f.y, f.x, k) = lerp(bounded(c0, f.row, k), bounded(c0 + 1, f.row, k), fc);
        // The line shifted by one row: a voxel reads its two rows from two
        // lines at one index (Halide 14 scalarises each read; one index
        // vector serves both).
        f.column_line_next(f.row, f.y, f.x, k) = f.column_line(f.row + 1, f.y, f.x, k);
        // Along the line w stays, so the row and the distance are affine in
        // z: per line their value at z = 0 and their slope, per voxel a
        // multiply-add each (and one division, the distance weight's). A line
        // on or behind the source's plane gets distance 0: no weight.
        Expr line_in_front = line_w > 1e-6f;
        f.line_rows(f.y, f.x, k) = Tuple(line_dot(vg::row_h) / safe_line_w, geometry(vg::row_h + 2, k) / safe_line_w,
                                         select(line_in_front, line_dot(vg::distance), 0.0f),
                                         select(line_in_front, geometry(vg::distance + 2, k), 0.0f));
        FuncRef lr = f.line_rows(f.y, f.x, f.view);
        Expr voxel_distance = lr[2] + lr[3] * gz;
        Expr weight_z = select(voxel_distance > 1e-6f, 1.0f / (voxel_distance * voxel_distance), 0.0f);
        auto [r0, fr] = detector_neighbour(lr[0] + lr[1] * gz, rows);
        f.backprojection(f.z, f.y, f.x) +=
            weight_z * lerp(f.column_line(r0, f.y, f.x, f.view), f.column_line_next(r0, f.y, f.x, f.view), fr);
        return f;
    }
    auto [c0, fc] = detector_neighbour(f.detector_point(f.z, f.y, f.x, f.view)[0], cols);
    auto [r0, fr] = detector_neighbour(f.detector_point(f.z, f.y, f.x, f.view)[1], rows);
    Expr wt = f.detector_point(f.z, f.y, f.x, f.view)[2];
    Expr top = lerp(bounded(c0, r0, f.view), bounded(c0 + 1, r0, f.view), fc);
    Expr bottom = lerp(bounded(c0, r0 + 1, f.view), bounded(c0 + 1, r0 + 1, f.view), fc);
    f.backprojection(f.z, f.y, f.x) += wt * lerp(top, bottom, fr);
    return f;
}

}  // namespace gjp
