#pragma once
// The Generalized Joseph Projector (Dittmann 2016, Algorithm 1) as pure Halide
// functions over a parametric ray. No scheduling here: see schedules/.
//
// Coordinates are voxel-grid units: voxel (ix, iy, iz) has its centre at the
// integer point (ix, iy, iz). A ray is an anchor `a` and a direction `r`
// (cone beam: r = pixel - source; parallel beam: r = beam direction; the
// anchor is a point of the ray near the volume). Along the driving axis
// m = argmax |r_k| the sampling points lie exactly on the grid planes p_m = i:
//     p(i) = o + i * rt,   rt = r / r_m,   o = a - a_m * rt   (so o_m = 0),
// where `o` is the ray's crossing of the plane p_m = 0 (the sampling offset
// written as a point). The driving axis enters only as data (a 0/1 mask per
// axis); the neighbour selection of Eq. 15 never asks which axis drives.
// A scene may promise that some axes never drive (`may_drive`): their masks
// are then the constant 0, the argmax runs over the others, and Halide folds
// the left-out axes' code away. The algorithm stays the same for every axis.
#include <array>
#include <functional>
#include <vector>

#include "Halide.h"
#include "gjp/ray_family.h"
#include "interpolation_kernels.h"

namespace gjp {

enum class Beam { cone, parallel };

struct GjpForwardFuncs {
    // Per ray (col, row, angle): Tuple of the sampling offset o_k, the
    // increment rt_k, the driving-axis mask, the first and last sampling
    // index inside the volume, and the step length in mm.
    Halide::Func ray{"ray"};
    // Per group of adjacent rows (col, group, angle): Tuple of the lowest first
    // and the highest last sampling index of its rays (generic form only).
    Halide::Func group_range{"group_range"};
    // Sum over sampling planes of the interpolated samples (before |rt|).
    Halide::Func ray_sum{"ray_sum"};
    // The line integral: ray_sum * |rt| in mm.
    Halide::Func projection{"projection"};
    // Column-shared form only (gjp_column_shared.h): per detector column and
    // sampling plane, the in-plane neighbours and their weights (Tuple: fl_x,
    // fl_y, cl_x, cl_y, w_fl, w_cl), and the in-plane interpolated volume line.
    Halide::Func in_plane{"in_plane"};
    Halide::Func line{"line"};
    // ... with blocks of sampling planes: per ray and block, the lowest z
    // floor neighbour, where the block's window of z values starts.
    Halide::Func window_base{"window_base"};
    Halide::RDom plane;            // the sampling index i along the driving axis
    Halide::Expr volume_shape[3];  // voxels along x, y, z (without the border)
    Halide::Var col{"col"}, row{"row"}, angle{"angle"};
    // Column-shared form: in_plane(i_plane, col, angle), line(z, i_plane, col, angle).
    Halide::Var z{"z"}, i_plane{"i_plane"};
};

// How a sampling point reads a voxel: volume(z, y, x), or the same value read
// another way (a schedule's choice: schedules/gather_instructions.h).
using VoxelRead = std::function<Halide::Expr(const Halide::Expr &x, const Halide::Expr &y, const Halide::Expr &z)>;

// How a sampling point reads a z pair where z never drives: w_fl V(x, y, fl)
// + w_cl V(x, y, cl), with cl = fl + 1, or cl = fl and then w_cl = 0
// (axis_neighbours); by default the two voxel reads, or one read of both (a
// schedule's choice: schedules/gather_instructions.h).
using ZPairRead =
    std::function<Halide::Expr(const Halide::Expr &x, const Halide::Expr &y, const Halide::Expr &fl,
                               const Halide::Expr &w_fl, const Halide::Expr &cl, const Halide::Expr &w_cl)>;

// The axes that may drive some ray of the scene (x, y, z); at least one.
using DrivingAxes = std::array<bool, 3>;
constexpr DrivingAxes all_axes_drive{true, true, true};

// Indices of the per-ray Tuple `ray`.
namespace ray_field {
constexpr int offset = 0;       // o_x, o_y, o_z: the ray at the plane p_m = 0
constexpr int increment = 3;    // rt_x, rt_y, rt_z
constexpr int drives = 6;       // 1 on the driving axis, else 0
constexpr int first_plane = 9;  // first and last sampling index inside
constexpr int last_plane = 10;  //   the volume (last < first: none)
constexpr int step_mm = 11;     // |rt| in mm
}  // namespace ray_field

// The floor/ceil neighbours along one axis of sampling point i, with their
// kernel weights (Algorithm 1, lines 9-14).
struct AxisNeighbours {
    Halide::Expr fl, cl, w_fl, w_cl;
};

// ... of the sampling point p_k(i) = o_k + i rt_k, drives_k the axis's
// driving-axis mask (0 or 1).
inline AxisNeighbours neighbours_along(const Halide::Expr &o_k, const Halide::Expr &rt_k, const Halide::Expr &drives_k,
                                       const Halide::Expr &i, const Halide::Expr &extent, Kernel kernel) {
    using namespace Halide;
    Expr p_k = o_k + cast<float>(i) * rt_k;  // sampling point
    // Clamped into the zero border: a point a hair outside it (where the
    // float range ends) reads border zeros, exactly as it would unclamped.
    Expr p_in = clamp(p_k, -1.0f, cast<float>(extent));
    Expr floor_p = floor(p_in);
    Expr w_fl = kernel_weight(kernel, p_in - floor_p);  // of the distance to the lower plane
    // On the driving axis d = 0, so w_fl = 1 already; the mask lifts w_cl
    // from 0 to 1 (Algorithm 1, line 14). Duplicated neighbours (integer
    // coordinates off the driving axis) get w_cl = 0.
    return {cast<int>(floor_p), cast<int>(ceil(p_in)), w_fl, 1.0f - w_fl + drives_k};
}

// ... along axis k of ray (col, row, angle)'s sampling point i.
inline AxisNeighbours axis_neighbours(const Halide::Func &ray, const Halide::Expr &col, const Halide::Expr &row,
                                      const Halide::Expr &angle, int k, const Halide::Expr &i,
                                      const Halide::Expr &extent, Kernel kernel, bool may_drive = true) {
    // An axis that never drives has the mask 0 as a constant, not as data.
    Halide::Expr drives_k = may_drive ? ray(col, row, angle)[ray_field::drives + k] : Halide::Expr(0.0f);
    return neighbours_along(ray(col, row, angle)[ray_field::offset + k], ray(col, row, angle)[ray_field::increment + k],
                            drives_k, i, extent, kernel);
}

// volume(z, y, x): the paper's layout with the rotation axis z fastest, with a
// one-voxel zero border (coordinates -1 .. N), so neighbours of sampling points
// up to one voxel outside the outermost centres read the zero exterior.
// geometry(k, angle): the projection's ray family (ray_family.h), prepared in
// double by the runtime.
// voxel_size: mm per voxel along x, y, z (turns |rt| into a length).
inline Halide::Expr largest_extent(const Halide::Expr volume_shape[3]) {
    return Halide::max(volume_shape[0], Halide::max(volume_shape[1], volume_shape[2]));
}

// Defines f.ray: per ray, its sampling offset and increment, driving axis,
// sampling range and step length. clip_z = false leaves z out of the range
// (for rays whose z never drives: past the z faces they read border zeros).
// oversample = s > 1: (col, row) index an s-times finer grid of rays, s x s
// per pixel at the centres of its sub-pixels (pencil-2x2).
inline void define_rays(GjpForwardFuncs &f, const Halide::Expr volume_shape[3], const Halide::Func &geometry,
                        const Halide::Expr voxel_size[3], Beam beam, bool clip_z = true, int oversample = 1,
                        const DrivingAxes &may_drive = all_axes_drive) {
    using namespace Halide;
    const Var &col = f.col, &row = f.row, &angle = f.angle;
    for (int k = 0; k < 3; k++) f.volume_shape[k] = volume_shape[k];

    // ---- The ray: anchor a and direction r (grid units) -------------------
    // Anchored near the volume (ray_family.h), so that float32 stays accurate
    // however far the source or the detector is.
    namespace rf = ray_family;
    auto G = [&](int k) { return geometry(k, angle); };
    Expr c = cast<float>(col), w = cast<float>(row);
    if (oversample > 1) {  // sub-pixel centres, in pixel units
        const float s = float(oversample);
        c = (c + 0.5f) / s - 0.5f;
        w = (w + 0.5f) / s - 0.5f;
    }
    Expr s_dot = G(rf::s00) + c * G(rf::su) + w * G(rf::sv);
    Expr to_plane = G(rf::h) / s_dot;  // h / s: anchor = source + (h / s) r
    Expr a[3], r[3];
    for (int k = 0; k < 3; k++) {
        Expr A = G(rf::A00 + k) + c * G(rf::Au + k) + w * G(rf::Av + k);
        a[k] = G(rf::B + k) + to_plane * A;
        r[k] = beam == Beam::cone ? A + s_dot * G(rf::n + k) : G(rf::n + k);
    }

    // ---- Driving axis m = argmax_k |r_k| over the axes that may drive -----
    // Ties go to the lowest index; the last candidate takes what is left.
    Expr abs_r[3] = {abs(r[0]), abs(r[1]), abs(r[2])};
    Expr drives[3];  // 1 on the driving axis, 0 elsewhere: data, not control
    std::vector<int> candidates;
    for (int k = 0; k < 3; k++)
        if (may_drive[k]) candidates.push_back(k);
    _halide_user_assert(!candidates.empty()) << "at least one axis must be allowed to drive";
    Expr taken = 0.0f;  // 1 once an earlier candidate drives
    for (size_t c = 0; c < candidates.size(); c++) {
        const int k = candidates[c];
        Expr largest = taken == 0.0f;
        for (size_t later = c + 1; later < candidates.size(); later++)
            largest = largest && abs_r[k] >= abs_r[candidates[later]];
        drives[k] = c + 1 == candidates.size() ? 1.0f - taken : select(largest, 1.0f, 0.0f);
        taken = taken + drives[k];
    }
    for (int k = 0; k < 3; k++)
        if (!may_drive[k]) drives[k] = Expr(0.0f);
    Expr r_m = drives[0] * r[0] + drives[1] * r[1] + drives[2] * r[2];
    Expr a_m = drives[0] * a[0] + drives[1] * a[1] + drives[2] * a[2];

    // ---- Sampling increment rt = r / r_m and offset o = a - a_m rt -------
    // On the driving axis both are set exactly (rt_m = 1, o_m = 0), so that
    // p_m(i) = i holds in float arithmetic too (Algorithm 1's assertion).
    Expr rt[3], o[3];
    for (int k = 0; k < 3; k++) {
        rt[k] = select(drives[k] == 1.0f, 1.0f, r[k] / r_m);
        o[k] = select(drives[k] == 1.0f, 0.0f, a[k] - a_m * rt[k]);
    }

    // ---- Exact clipping of the sampling range ----------------------------
    // A sampling point contributes while every non-driving coordinate lies in
    // [-1, N_k] (the zero exterior: up to one voxel beyond the outer centres);
    // along the driving axis the planes run over 0 .. N_m - 1. Each bound is
    // linear in i, so the admitted range is an intersection of intervals.
    // A near-zero increment is replaced by a tiny one so that the interval
    // becomes all or nothing without dividing by zero (no Inf, no NaN).
    Expr i_lo = Expr(-1e30f), i_hi = Expr(1e30f);
    for (int k = 0; k < (clip_z ? 3 : 2); k++) {
        Expr lo = -1.0f + drives[k];
        Expr hi = cast<float>(volume_shape[k]) - drives[k];
        Expr rt_safe = select(abs(rt[k]) < 1e-20f, 1e-20f, rt[k]);
        Expr t_lo = (lo - o[k]) / rt_safe, t_hi = (hi - o[k]) / rt_safe;
        i_lo = max(i_lo, min(t_lo, t_hi));
        i_hi = min(i_hi, max(t_lo, t_hi));
    }
    if (beam == Beam::cone) {
        // Only the source-to-pixel segment is integrated.
        Expr source_m = a_m - to_plane * r_m, pixel_m = source_m + r_m;
        i_lo = max(i_lo, min(source_m, pixel_m));
        i_hi = min(i_hi, max(source_m, pixel_m));
    }
    Expr n_max = largest_extent(volume_shape);
    Expr first = cast<int>(ceil(clamp(i_lo, -1.0f, cast<float>(n_max))));
    Expr last = cast<int>(floor(clamp(i_hi, -2.0f, cast<float>(n_max))));

    // |rt| in mm: the length of ray between two sampling planes.
    Expr step[3] = {rt[0] * voxel_size[0], rt[1] * voxel_size[1], rt[2] * voxel_size[2]};
    Expr step_mm = sqrt(step[0] * step[0] + step[1] * step[1] + step[2] * step[2]);

    f.ray(col, row, angle) =
        Tuple(o[0], o[1], o[2], rt[0], rt[1], rt[2], drives[0], drives[1], drives[2], first, last, step_mm);
}

// Rays are clipped in groups of `ray_group` adjacent detector rows: the
// group loops over the union of its rays' ranges (exact when the group is one
// ray), and each ray drops its samples outside its own range. A group shares
// one loop, so SIMD lanes stay dense and no sample is tested with a branch.
// Defines f.group_range and restricts f.plane to it.
inline void restrict_to_group_range(GjpForwardFuncs &f, int ray_group) {
    using namespace Halide;
    const Var &col = f.col, &row = f.row, &angle = f.angle;
    Var group("group");
    RDom member(0, ray_group, "member");
    Expr member_row = group * ray_group + member;
    f.group_range(col, group, angle) = Tuple(largest_extent(f.volume_shape), -1);
    f.group_range(col, group, angle) =
        Tuple(min(f.group_range(col, group, angle)[0], f.ray(col, member_row, angle)[ray_field::first_plane]),
              max(f.group_range(col, group, angle)[1], f.ray(col, member_row, angle)[ray_field::last_plane]));
    Expr group_of_row = row / ray_group;
    const RVar &i = f.plane.x;
    f.plane.where(i >= f.group_range(col, group_of_row, angle)[0] && i <= f.group_range(col, group_of_row, angle)[1]);
}

// Whether sampling plane i lies in the ray's own range.
inline Halide::Expr inside_ray_range(const GjpForwardFuncs &f, const Halide::Expr &i) {
    return i >= f.ray(f.col, f.row, f.angle)[ray_field::first_plane] &&
           i <= f.ray(f.col, f.row, f.angle)[ray_field::last_plane];
}

// Defines f.ray_sum, the sum over f.plane of `sample` (one ray's term at one
// sampling plane), and returns the line integral ray_sum * |rt| in mm.
inline Halide::Expr define_ray_integral(GjpForwardFuncs &f, const Halide::Expr &sample) {
    f.ray_sum(f.col, f.row, f.angle) = 0.0f;
    f.ray_sum(f.col, f.row, f.angle) += sample;
    return f.ray_sum(f.col, f.row, f.angle) * f.ray(f.col, f.row, f.angle)[ray_field::step_mm];
}

// The generic GJP forward projector: any geometry, any driving axis.
// volume(z, y, x), geometry, voxel_size: as for define_rays.
// ray_group: adjacent detector rows that share one sampling loop (see below);
// 0: no shared range, all planes. read: how a voxel is read (default: the
// call volume(z, y, x)); read_z_pair: how a z pair is read where z never
// drives (default: two voxel reads).
inline GjpForwardFuncs define_gjp_forward(const Halide::Func &volume, const Halide::Expr volume_shape[3],
                                          const Halide::Func &geometry, const Halide::Expr voxel_size[3], Kernel kernel,
                                          Beam beam, int ray_group, const DrivingAxes &may_drive = all_axes_drive,
                                          const VoxelRead &read = {}, const ZPairRead &read_z_pair = {}) {
    using namespace Halide;
    GjpForwardFuncs f;
    const Var &col = f.col, &row = f.row, &angle = f.angle;
    define_rays(f, volume_shape, geometry, voxel_size, beam, /*clip_z=*/true, /*oversample=*/1, may_drive);
    Expr n_max = largest_extent(volume_shape);

    // ---- The sampling range of a group of rays (restrict_to_group_range) --
    // ray_group = 0: no group range; every ray walks all planes and drops the
    // samples outside its own range (for Halide's autoschedulers, which in
    // Halide 14 do not see a Func called only from an RDom predicate).
    f.plane = RDom(0, n_max, "plane");
    const RVar &i = f.plane.x;
    if (ray_group > 0) restrict_to_group_range(f, ray_group);

    // ---- Sampling points, Eq. 15 neighbours and kernel weights ----------
    Expr inside = inside_ray_range(f, i);

    Expr fl[3], cl[3], w_fl[3], w_cl[3];
    for (int k = 0; k < 3; k++) {
        AxisNeighbours n = axis_neighbours(f.ray, col, row, angle, k, i, volume_shape[k], kernel, may_drive[k]);
        fl[k] = n.fl, cl[k] = n.cl, w_fl[k] = n.w_fl, w_cl[k] = n.w_cl;
    }
    // Eq. 15: the four neighbours, the same expression whichever axis drives.
    auto V = [&](const Expr &x, const Expr &y, const Expr &z) { return read ? read(x, y, z) : volume(z, y, x); };
    Expr sample;
    if (may_drive[2]) {
        sample = V(fl[0], fl[1], fl[2]) * (w_fl[0] * w_fl[1] * w_fl[2]) +
                 V(fl[0], cl[1], cl[2]) * (w_fl[0] * w_cl[1] * w_cl[2]) +
                 V(cl[0], fl[1], cl[2]) * (w_cl[0] * w_fl[1] * w_cl[2]) +
                 V(cl[0], cl[1], fl[2]) * (w_cl[0] * w_cl[1] * w_fl[2]);
    } else {
        // Where z never drives, the driving axis is x or y, with fl = cl = i
        // and weights 1 there, so the same four neighbours are two z pairs,
        // at the in-plane neighbours (fl_x, fl_y) and (cl_x, cl_y), as in the
        // column-shared form (gjp_column_shared.h).
        auto z_pair = [&](const Expr &x, const Expr &y) {
            return read_z_pair ? read_z_pair(x, y, fl[2], w_fl[2], cl[2], w_cl[2])
                               : V(x, y, fl[2]) * w_fl[2] + V(x, y, cl[2]) * w_cl[2];
        };
        sample = z_pair(fl[0], fl[1]) * (w_fl[0] * w_fl[1]) + z_pair(cl[0], cl[1]) * (w_cl[0] * w_cl[1]);
    }

    // A select, not a multiplication by 0/1: a NaN voxel read by a lane
    // outside its own range must not reach that ray.
    f.projection(col, row, angle) = define_ray_integral(f, select(inside, sample, 0.0f));
    return f;
}

}  // namespace gjp
