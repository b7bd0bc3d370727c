#pragma once
// The matched GJP backprojector with the work of a detector column shared by
// its rows: the transpose of gjp_column_shared.h, for the same scenes (rows
// step along z and z never drives; the runtime checks, registry.cpp).
//
// The forward form factors Eq. 15 into an in-plane pair and a z pair,
//     sample(row, i) = sum_{z in fl, cl} w_z(row, i) * line(z, i),
//     line(z, i) = w_fl,xy V(fl_x, fl_y, z) + w_cl,xy V(cl_x, cl_y, z),
// so its transpose runs the factors backwards: per column and sampling
// plane, the rows scatter their values times w_z into a z line (short, in
// L1),
//     line_backprojection(z, i) = sum_rows [z = fl_z] w_fl,z v_row + [z = cl_z] w_cl,z v_row,
// and the line is added, times the in-plane weights, into the two volume
// lines (fl_x, fl_y, .) and (cl_x, cl_y, .): dense along z, the volume's
// fastest axis, where gjp_backward_algorithm.h scatters four single voxels
// per sample. The same operator, in a different order of additions.
#include "Halide.h"
#include "gjp_backward_algorithm.h"
#include "gjp_column_shared.h"

namespace gjp {

// As define_gjp_backward (GJP models, one ray per pixel): projection,
// detector_shape, volume_shape, geometry, voxel_size, kernel, beam, workers.
inline GjpBackwardFuncs define_gjp_backward_column_shared(
    const Halide::Func &projection, const Halide::Expr detector_shape[3], const Halide::Expr volume_shape[3],
    const Halide::Func &geometry, const Halide::Expr voxel_size[3], Kernel kernel, Beam beam, int workers) {
    using namespace Halide;
    GjpBackwardFuncs b;
    // The forward form's rays: z never drives, and the sampling range is the
    // column's (in-plane bounds only); past a z face a row's neighbours
    // clamp into the border, which the result leaves out.
    GjpForwardFuncs rays;
    DrivingAxes in_plane_axes = all_axes_drive;
    in_plane_axes[2] = false;
    define_rays(rays, volume_shape, geometry, voxel_size, beam, /*clip_z=*/false, /*oversample=*/1, in_plane_axes);
    b.ray = rays.ray;
    b.col = rays.col, b.row = rays.row, b.angle = rays.angle;
    // (A column share's tail past the last column reads that column: its
    // rays are dropped by the predicate below.)
    b.ray_weight(b.col, b.row, b.angle) = projection(min(b.col, detector_shape[0] - 1), b.row, b.angle) *
                                          b.ray(b.col, b.row, b.angle)[ray_field::step_mm];

    const Expr &cols = detector_shape[0], &rows = detector_shape[1], &n_angles = detector_shape[2];
    const WorkerShares shares = worker_shares(workers, cols, n_angles);

    // ---- Per column and sampling plane: the rows into a z line ----------
    Var i_plane("i_plane");
    b.row_sample = RDom({{0, 2}, {0, rows}}, "row_sample");
    const RVar &z_neighbour = b.row_sample.x, &r_row = b.row_sample.y;
    AxisNeighbours nz = axis_neighbours(b.ray, b.col, b.row, b.angle, 2, i_plane, volume_shape[2], kernel,
                                        /*may_drive=*/false);
    b.z_pair(b.row, i_plane, b.col, b.angle) = Tuple(nz.fl, nz.cl, nz.w_fl, nz.w_cl);
    FuncRef zp = b.z_pair(r_row, i_plane, b.col, b.angle);
    Expr to_ceil = z_neighbour == 1;
    b.line_backprojection(b.z, i_plane, b.col, b.angle) = 0.0f;
    b.line_backprojection(clamp(select(to_ceil, zp[1], zp[0]), -1, volume_shape[2]), i_plane, b.col, b.angle) +=
        b.ray_weight(b.col, r_row, b.angle) * select(to_ceil, zp[3], zp[2]);

    // ---- The column's in-plane pair, as in the forward form -------------
    b.in_plane(i_plane, b.col, b.angle) =
        in_plane_pair(b.ray, b.col, b.angle, i_plane, volume_shape, kernel, in_plane_axes);

    // ---- Each line into the volume, along all z ---------------------------
    Expr n_max = largest_extent(volume_shape);
    b.ray_sample =
        RDom({{0, 2}, {0, n_max}, {0, shares.columns_per_share}, {0, shares.angles_per_share}}, "ray_sample");
    const RVar &xy_neighbour = b.ray_sample[0], &i = b.ray_sample[1];
    Expr r_col = b.column_share * shares.columns_per_share + b.ray_sample[2];
    Expr unclamped_angle = b.view_share * shares.angles_per_share + b.ray_sample[3];
    Expr a = min(unclamped_angle, n_angles - 1);
    b.ray_sample.where(i >= b.ray(r_col, 0, a)[ray_field::first_plane] &&
                       i <= b.ray(r_col, 0, a)[ray_field::last_plane] && r_col < cols && unclamped_angle < n_angles);
    FuncRef p = b.in_plane(i, r_col, a);
    Expr to_ceil_xy = xy_neighbour == 1;
    Expr vx = clamp(select(to_ceil_xy, p[2], p[0]), -1, volume_shape[0]);
    Expr vy = clamp(select(to_ceil_xy, p[3], p[1]), -1, volume_shape[1]);
    b.partial_backprojection(b.z, b.y, b.x, b.column_share, b.view_share) = 0.0f;
    b.partial_backprojection(b.z, vy, vx, b.column_share, b.view_share) +=
        b.line_backprojection(b.z, i, r_col, a) * select(to_ceil_xy, p[5], p[4]);

    sum_partial_volumes(b, shares, n_angles);
    return b;
}

}  // namespace gjp
