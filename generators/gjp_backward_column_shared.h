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
#include "gjp/column_shared_blocks.h"
#include "gjp_backward_algorithm.h"
#include "gjp_column_shared.h"

namespace gjp {

// As define_gjp_backward (GJP models, one ray per pixel): projection,
// detector_shape, volume_shape, geometry, voxel_size, kernel, beam. The
// result is b.backprojection itself (no partial volumes).
inline GjpBackwardFuncs define_gjp_backward_column_shared(
    const Halide::Func &projection, const Halide::Expr detector_shape[3], const Halide::Expr volume_shape[3],
    const Halide::Func &geometry, const Halide::Expr voxel_size[3], Kernel kernel, Beam beam, int plane_chunk = 0) {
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

    // ---- Per column and sampling plane: the rows into a z line ----------
    const Var &i_plane = b.i_plane;
    b.row_sample = RDom({{0, 2}, {0, rows}}, "row_sample");
    const RVar &z_neighbour = b.row_sample.x, &r_row = b.row_sample.y;
    // A row's z at plane i is o_z + i rt_z; z never drives (no mask).
    Expr o_z = b.ray(b.col, b.row, b.angle)[ray_field::offset + 2];
    Expr rt_z = b.ray(b.col, b.row, b.angle)[ray_field::increment + 2];
    Expr v_row = b.ray_weight(b.col, b.row, b.angle);
    if (plane_chunk > 0) {
        // Passes in chunks (below) visit each column once per chunk: its rows'
        // o_z and rt_z, affine in the row (the rows of a column lie on one
        // line parallel to z), come from its first and last rows, as their
        // values at row 0 and their steps per row.
        Expr last = max(rows - 1, 1);
        Expr o_first = b.ray(b.col, 0, b.angle)[ray_field::offset + 2];
        Expr rt_first = b.ray(b.col, 0, b.angle)[ray_field::increment + 2];
        Expr per_row = 1.0f / cast<float>(last);
        b.column_z(b.col, b.angle) =
            Tuple(o_first, (b.ray(b.col, last, b.angle)[ray_field::offset + 2] - o_first) * per_row, rt_first,
                  (b.ray(b.col, last, b.angle)[ray_field::increment + 2] - rt_first) * per_row);
        FuncRef cz = b.column_z(b.col, b.angle);
        Expr row = cast<float>(b.row);
        o_z = cz[0] + row * cz[1];
        rt_z = cz[2] + row * cz[3];
    }
    AxisNeighbours nz = neighbours_along(o_z, rt_z, Expr(0.0f), i_plane, volume_shape[2], kernel);
    // Each row's floor z neighbour, clamped into the line's border (a
    // neighbour past a z face lands there and is left out), and its value
    // times each neighbour's weight: worked out across the rows, in vectors,
    // so that the scalar scatter below only moves values. The ceiling is
    // fl + 1, or fl itself with w_cl = 0 (an integer z, or past the top
    // face; w_fl(0) = 1 for both kernels): adding 0 at fl + 1 changes
    // nothing, so the rows need no second index.
    b.z_pair(b.row, i_plane, b.col, b.angle) =
        Tuple(clamp(nz.fl, -1, volume_shape[2]), v_row * nz.w_fl, v_row * nz.w_cl);
    FuncRef zp = b.z_pair(r_row, i_plane, b.col, b.angle);
    b.line_backprojection(b.z, i_plane, b.col, b.angle) = 0.0f;
    b.line_backprojection(unsafe_promise_clamped(zp[0], -1, volume_shape[2]) + z_neighbour, i_plane, b.col, b.angle) +=
        select(z_neighbour == 1, zp[2], zp[1]);

    // ---- The column's in-plane pair, as in the forward form -------------
    b.in_plane(i_plane, b.col, b.angle) =
        in_plane_pair(b.ray, b.col, b.angle, i_plane, volume_shape, kernel, in_plane_axes);

    // ---- Each line into the volume, along all z ---------------------------
    // A neighbour outside the volume is left out (the zero exterior takes
    // nothing), so every write lands inside the output.
    Expr n_max = largest_extent(volume_shape);
    Expr r_col, a, i, xy_neighbour, in_this_pass = Internal::const_true();
    if (plane_chunk > 0) {
        // Two passes, one per in-plane axis, each taking the columns that
        // drive along it (their sampling plane i is then the voxels' index on
        // that axis), through the volume in chunks of plane_chunk planes:
        // every view's columns are added into a chunk while it is in cache.
        // The chunks of a pass hold disjoint voxels.
        Expr chunks = (n_max + plane_chunk - 1) / plane_chunk;
        b.ray_sample = RDom({{0, 2}, {0, plane_chunk}, {0, cols}, {0, n_angles}, {0, chunks}, {0, 2}}, "ray_sample");
        namespace d = chunked_ray_sample_dim;
        xy_neighbour = b.ray_sample[d::in_plane_neighbour];
        i = b.ray_sample[d::chunk] * plane_chunk + b.ray_sample[d::plane_in_chunk];
        r_col = b.ray_sample[d::col];
        a = b.ray_sample[d::angle];
        // (A Func of its own: Halide 14's StorageFlattening fails on the ray
        // Tuple's mask read in the predicate.)
        b.column_pass(b.col, b.angle) = select(b.ray(b.col, 0, b.angle)[ray_field::drives + 0] == 1.0f, 0, 1);
        in_this_pass = b.column_pass(r_col, a) == b.ray_sample[d::axis];
    } else {
        // Views one after the other; within a view, blocks of columns: first
        // the even blocks, then the odd ones, each parity's blocks at once
        // (they touch disjoint voxel lines, column_shared_blocks.h), all into
        // one volume.
        const int block = column_shared_backward_column_block;
        Expr block_pairs = (cols + 2 * block - 1) / (2 * block);
        b.ray_sample = RDom({{0, 2}, {0, n_max}, {0, block}, {0, block_pairs}, {0, 2}, {0, n_angles}}, "ray_sample");
        namespace d = column_ray_sample_dim;
        xy_neighbour = b.ray_sample[d::in_plane_neighbour];
        i = b.ray_sample[d::plane];
        r_col = (2 * b.ray_sample[d::block_pair] + b.ray_sample[d::parity]) * block + b.ray_sample[d::col_in_block];
        a = b.ray_sample[d::angle];
    }
    FuncRef p = b.in_plane(i, r_col, a);
    Expr to_ceil_xy = xy_neighbour == 1;
    Expr ux = select(to_ceil_xy, p[2], p[0]), uy = select(to_ceil_xy, p[3], p[1]);
    b.ray_sample.where(in_this_pass && r_col < cols && i >= b.ray(r_col, 0, a)[ray_field::first_plane] &&
                       i <= b.ray(r_col, 0, a)[ray_field::last_plane] && ux >= 0 && ux < volume_shape[0] && uy >= 0 &&
                       uy < volume_shape[1]);
    Expr vx = clamp(ux, 0, volume_shape[0] - 1), vy = clamp(uy, 0, volume_shape[1] - 1);
    b.backprojection(b.z, b.y, b.x) = 0.0f;
    b.backprojection(b.z, vy, vx) += b.line_backprojection(b.z, i, r_col, a) * select(to_ceil_xy, p[5], p[4]);
    return b;
}

}  // namespace gjp
