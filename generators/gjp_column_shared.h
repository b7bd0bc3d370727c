#pragma once
// GJP forward projection with the work of a detector column shared by its rows.
//
// Where the detector rows step along the rotation axis (v parallel to z) and
// z never drives (circular or helical scans about z with a cone half-angle
// under 45 degrees; scans about x or y reach the pipelines relabelled so that
// their rotation axis is z, docs/conventions.md), every ray of a column has the
// same in-plane line: the same driving axis, in-plane sampling coordinate,
// neighbours and weights.
// Eq. 15's four neighbours then factor into an in-plane pair and a z pair:
//     sample = sum_{z in fl, cl} w_z * line(z),
//     line(z) = w_fl,x w_fl,y V(fl_x, fl_y, z) + w_cl,x w_cl,y V(cl_x, cl_y, z)
// (the driving axis has fl = cl = i and weights 1), so the line is
// interpolated once per column and sampling plane, along all z, with dense
// loads; each row then interpolates only along z. Same values as
// gjp_algorithm.h, in a different order of operations. The runtime uses this
// form only for scenes that satisfy its conditions (runtime/src/registry.cpp).
#include "Halide.h"
#include "gjp/column_shared_blocks.h"
#include "gjp_algorithm.h"

namespace gjp {

// A column's in-plane pair at sampling plane i, the same for all its rows
// (row 0's rays stand for them): Tuple fl_x, fl_y, cl_x, cl_y, w_fl, w_cl,
// the weights the products of the x and y kernel weights.
inline Halide::Tuple in_plane_pair(const Halide::Func &ray, const Halide::Expr &col, const Halide::Expr &angle,
                                   const Halide::Expr &i, const Halide::Expr volume_shape[3], Kernel kernel,
                                   const DrivingAxes &in_plane) {
    AxisNeighbours nx = axis_neighbours(ray, col, 0, angle, 0, i, volume_shape[0], kernel, in_plane[0]);
    AxisNeighbours ny = axis_neighbours(ray, col, 0, angle, 1, i, volume_shape[1], kernel, in_plane[1]);
    return Halide::Tuple(nx.fl, ny.fl, nx.cl, ny.cl, nx.w_fl * ny.w_fl, nx.w_cl * ny.w_cl);
}

// plane_block = B > 0: the z interpolation of B consecutive sampling planes
// of a row reads one window of three z values per plane, line(z0 .. z0 + 2),
// where z0 is the row's lowest z floor neighbour in the block: dense loads
// across the planes of the block instead of a gather per row. Exact where
// z moves less than one voxel over the block, |rt_z| (B - 1) < 1: the
// runtime checks that condition on the scene (scene_analysis.h).
// plane_block = 0: each row gathers its two z neighbours from the line.
inline GjpForwardFuncs define_gjp_forward_column_shared(const Halide::Func &volume, const Halide::Expr volume_shape[3],
                                                        const Halide::Func &geometry, const Halide::Expr voxel_size[3],
                                                        Kernel kernel, Beam beam,
                                                        const DrivingAxes &may_drive = all_axes_drive,
                                                        int plane_block = 0) {
    using namespace Halide;
    GjpForwardFuncs f;
    const Var &col = f.col, &row = f.row, &angle = f.angle;
    // The form's condition: z never drives, so its mask is the constant 0.
    DrivingAxes in_plane = may_drive;
    in_plane[2] = false;
    _halide_user_assert(in_plane[0] || in_plane[1]) << "the column-shared form needs x or y to drive";
    // The sampling range from the in-plane bounds (and the cone's segment)
    // only: the same for every row of the column. Where a row's ray leaves
    // through a z face, its z neighbours clamp into the zero border.
    define_rays(f, volume_shape, geometry, voxel_size, beam, /*clip_z=*/false, /*oversample=*/1, in_plane);
    Expr n_max = largest_extent(volume_shape);

    // ---- The in-plane interpolated line, per column and sampling plane ----
    // The column's in-plane quantities are those of any of its rays: row 0's.
    const Var &z = f.z, &i_plane = f.i_plane;
    f.in_plane(i_plane, col, angle) = in_plane_pair(f.ray, col, angle, i_plane, volume_shape, kernel, in_plane);
    // (The neighbour indices lie in the bordered volume by construction,
    // axis_neighbours clamps the sampling point: promised to Halide, so that
    // it does not clamp them again on every read.)
    FuncRef p = f.in_plane(i_plane, col, angle);
    auto in_x = [&](const Expr &e) { return unsafe_promise_clamped(e, -1, volume_shape[0]); };
    auto in_y = [&](const Expr &e) { return unsafe_promise_clamped(e, -1, volume_shape[1]); };
    f.line(z, i_plane, col, angle) =
        volume(z, in_y(p[1]), in_x(p[0])) * p[4] + volume(z, in_y(p[3]), in_x(p[2])) * p[5];

    // ---- Per row: interpolation along z only ------------------------------
    f.plane = RDom(0, n_max, "plane");
    const RVar &i = f.plane.x;
    f.plane.where(i >= f.ray(col, 0, angle)[ray_field::first_plane] &&
                  i <= f.ray(col, 0, angle)[ray_field::last_plane]);
    AxisNeighbours nz = axis_neighbours(f.ray, col, row, angle, 2, i, volume_shape[2], kernel, false);
    Expr sample;
    if (plane_block > 0) {
        // z is monotone along the ray, so the block's lowest floor neighbour
        // is that of its first or its last plane.
        Var block("block");
        Expr block_first = block * plane_block;
        f.window_base(col, row, angle, block) = min(
            axis_neighbours(f.ray, col, row, angle, 2, block_first, volume_shape[2], kernel, false).fl,
            axis_neighbours(f.ray, col, row, angle, 2, block_first + (plane_block - 1), volume_shape[2], kernel, false)
                .fl);
        Expr z0 = f.window_base(col, row, angle, i / plane_block);
        // fl is z0 or z0 + 1, cl is fl or fl + 1 (then with weight 0): the
        // window's weights, one of them 0. (Past the top border the window
        // reads the border again, with weight 0.)
        Expr at_z0 = nz.fl == z0;
        auto window = [&](int e) { return f.line(min(z0 + e, volume_shape[2]), i, col, angle); };
        sample = window(0) * select(at_z0, nz.w_fl, 0.0f) + window(1) * select(at_z0, nz.w_cl, nz.w_fl) +
                 window(2) * select(at_z0, 0.0f, nz.w_cl);
    } else {
        sample = f.line(nz.fl, i, col, angle) * nz.w_fl + f.line(nz.cl, i, col, angle) * nz.w_cl;
    }

    f.projection(col, row, angle) = define_ray_integral(f, sample);
    return f;
}

}  // namespace gjp
