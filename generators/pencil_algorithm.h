#pragma once
// The pencil-beam forward projector (Siddon 1985: exact intersection lengths
// of a ray with the voxels) in the form of GJP's traversal, as the paper notes:
// the same sampling planes and four-neighbour access, with a ray-length
// kernel in place of the interpolation kernel. No scheduling here.
//
// Why four cells suffice: the slab of voxel layer i along the driving axis,
// p_m in [i - 1/2, i + 1/2], holds the ray over one unit of the driving
// coordinate, during which every other coordinate moves by |rt_k| <= 1, so
// it crosses at most one cell boundary per axis, the one nearest to the
// sampling point p_k(i): beta = floor(p_k) + 1/2. Along axis k the ray meets
// GJP's floor neighbour c = floor(p_k) and c + 1, divided at beta; the
// parameter s in [-1/2, 1/2] (p = p(i + s)) where it lies in the upper cell
// is an interval U_k ending at one end of the slab, the lower cell's is the
// rest L_k. The length inside cell (side_x, side_y, side_z) is
// |S_x & S_y & S_z| |rt| (mm). On the driving axis both sides are the
// whole slab and both cells are layer i, so Eq. 15's four neighbours
// (fl,fl,fl), (fl,cl,cl), (cl,fl,cl), (cl,cl,fl) are the four cells of the
// slab whichever axis drives: again no case split on m.
#include "Halide.h"
#include "gjp_algorithm.h"

namespace gjp {

// One axis of a slab: the two cells and the s-intervals of the ray in each.
struct SlabAxis {
    Halide::Expr lower_cell, upper_cell;
    Halide::Expr lower_lo, lower_hi, upper_lo, upper_hi;  // intervals in s
};

inline SlabAxis slab_axis(const Halide::Func &ray, const Halide::Expr &col, const Halide::Expr &row,
                          const Halide::Expr &angle, int k, const Halide::Expr &i, const Halide::Expr &extent) {
    using namespace Halide;
    Expr o_k = ray(col, row, angle)[ray_field::offset + k];
    Expr rt_k = ray(col, row, angle)[ray_field::increment + k];
    Expr on_driving_axis = ray(col, row, angle)[ray_field::drives + k] == 1.0f;
    // The sampling point at the slab's centre plane, clamped into the zero
    // border as in GJP (outside it every cell read is a border zero).
    Expr p = clamp(o_k + cast<float>(i) * rt_k, -1.0f, cast<float>(extent));
    Expr c = floor(p);
    Expr beta = c + 0.5f;  // the boundary between cells c and c + 1, nearest to p
    // Where the ray crosses beta, in s; a zero increment never crosses (the
    // tiny one puts the crossing far outside, on the side the ray lies).
    Expr rt_safe = select(abs(rt_k) < 1e-20f, 1e-20f, rt_k);
    Expr s_cross = clamp((beta - p) / rt_safe, -0.5f, 0.5f);
    Expr rising = rt_safe > 0.0f;  // upper cell after the crossing
    SlabAxis a;
    // The upper cell is N_k + 1 (past the border) only at p = N_k, where its
    // interval is empty (|rt| <= 1): clamp the index into the border.
    a.lower_cell = cast<int>(c);
    a.upper_cell = select(on_driving_axis, cast<int>(c), min(cast<int>(c) + 1, extent));
    a.upper_lo = select(on_driving_axis, -0.5f, select(rising, s_cross, -0.5f));
    a.upper_hi = select(on_driving_axis, 0.5f, select(rising, 0.5f, s_cross));
    a.lower_lo = select(on_driving_axis, -0.5f, select(rising, -0.5f, s_cross));
    a.lower_hi = select(on_driving_axis, 0.5f, select(rising, s_cross, 0.5f));
    return a;
}

// oversample: rays per pixel along each detector axis (1: pencil; 2: the
// pencil beam oversampled 2 x 2 at the pixel's quarter points, averaged).
// ray_group: as for define_gjp_forward. Funcs ray, group_range and ray_sum are
// over the (finer, when oversampled) grid of rays; projection over pixels.
inline GjpForwardFuncs define_pencil_forward(const Halide::Func &volume, const Halide::Expr volume_shape[3],
                                             const Halide::Func &geometry, const Halide::Expr voxel_size[3], Beam beam,
                                             int oversample, int ray_group) {
    using namespace Halide;
    GjpForwardFuncs f;
    const Var &col = f.col, &row = f.row, &angle = f.angle;
    define_rays(f, volume_shape, geometry, voxel_size, beam, /*clip_z=*/true, oversample);
    Expr n_max = largest_extent(volume_shape);

    // ---- Slabs of the driving axis, in groups of rows (as in GJP) ---------
    f.plane = RDom(0, n_max, "plane");
    const RVar &i = f.plane.x;
    restrict_to_group_range(f, ray_group);
    Expr inside = inside_ray_range(f, i);

    SlabAxis ax[3];
    for (int k = 0; k < 3; k++) ax[k] = slab_axis(f.ray, col, row, angle, k, i, volume_shape[k]);
    // The ray-length kernel: the length (in s) of the slab inside a cell.
    auto length = [&](bool upper_x, bool upper_y, bool upper_z) {
        const bool upper[3] = {upper_x, upper_y, upper_z};
        Expr lo = Expr(-0.5f), hi = Expr(0.5f);
        for (int k = 0; k < 3; k++) {
            lo = max(lo, upper[k] ? ax[k].upper_lo : ax[k].lower_lo);
            hi = min(hi, upper[k] ? ax[k].upper_hi : ax[k].lower_hi);
        }
        return max(hi - lo, 0.0f);
    };
    auto cell = [&](bool ux, bool uy, bool uz) {
        return volume(uz ? ax[2].upper_cell : ax[2].lower_cell, uy ? ax[1].upper_cell : ax[1].lower_cell,
                      ux ? ax[0].upper_cell : ax[0].lower_cell);
    };
    Expr slab =
        cell(false, false, false) * length(false, false, false) + cell(false, true, true) * length(false, true, true) +
        cell(true, false, true) * length(true, false, true) + cell(true, true, false) * length(true, true, false);

    Expr ray_integral = define_ray_integral(f, select(inside, slab, 0.0f));
    if (oversample == 1) {
        f.projection(col, row, angle) = ray_integral;
    } else {
        Func sub_ray("sub_ray");
        sub_ray(col, row, angle) = ray_integral;
        RDom sub(0, oversample, 0, oversample, "sub");
        f.projection(col, row, angle) =
            sum(sub_ray(col * oversample + sub.x, row * oversample + sub.y, angle)) / float(oversample * oversample);
    }
    return f;
}

}  // namespace gjp
