#pragma once
// The matched GJP backprojector: the exact transpose of the forward projector
// of gjp_algorithm.h, as pure Halide functions. No scheduling here: see
// schedules/cpu_simd_backward.h and schedules/opencl_backward.h.
//
// The forward projector sums, per ray, over the sampling planes i of its own
// sampling range, the Eq. 15 neighbours of the sampling point weighted by the
// kernel, and scales by |rt| in mm. Its transpose therefore takes every ray
// (col, row, angle), every sampling plane of that ray's own range and every
// one of the four Eq. 15 neighbours, and adds the projection value times the
// same weight times |rt| to that neighbour voxel: a scatter. Neighbours on the
// one-voxel zero border are outside the volume; the forward projector reads
// zeros there, so their contributions are dropped (scattered into a border
// that the result leaves out).
//
// The pencil-beam models (pencil_algorithm.h) read the same four cells per
// slab with ray lengths for weights, over a finer grid of rays when
// oversampled: the same scatter is their transpose.
#include "Halide.h"
#include "gjp_algorithm.h"
#include "pencil_algorithm.h"

namespace gjp {

struct GjpBackwardFuncs {
    // The rays of the forward projector (define_rays): the same Tuple.
    Halide::Func ray{"ray"};
    // Per ray: the projection value times the step length |rt| in mm, the
    // factor every one of its sampling points scatters.
    Halide::Func ray_weight{"ray_weight"};
    // partial_backprojection(z, y, x, column_share, view_share): the
    // backprojection of one worker's share of the views and detector columns.
    // One worker: a single scatter target (the schedule adds atomically).
    Halide::Func partial_backprojection{"partial_backprojection"};
    // backprojection(z, y, x): the sum of the workers' partial volumes.
    Halide::Func backprojection{"backprojection"};
    // The scatter's domain: Eq. 15 neighbour, sampling plane, detector row,
    // detector column and view within the worker's share (innermost first).
    // (Column-shared form: in-plane neighbour, sampling plane, column in its
    // block, block pair, block parity, view; it scatters into backprojection
    // itself and has no partial volumes.)
    Halide::RDom ray_sample;
    Halide::RDom worker_sum;
    // Column-shared form only (gjp_backward_column_shared.h): per column and
    // sampling plane, the in-plane pair (as the forward form's in_plane), each
    // row's z pair (Tuple: fl_z in -1 .. N_z, and the row's value times w_fl
    // and w_cl), and the z line the rows scatter into; row_sample: z
    // neighbour, detector row.
    Halide::Func in_plane{"in_plane"};
    Halide::Func z_pair{"z_pair"};
    Halide::Func line_backprojection{"line_backprojection"};
    Halide::RDom row_sample;
    // ... in passes over chunks of planes: each column's pass (0: x drives,
    // 1: y drives), column_pass(col, angle), and its first and last rows' o_z
    // and rt_z (Tuple), column_z(col, angle).
    Halide::Func column_pass{"column_pass"}, column_z{"column_z"};
    Halide::Var z{"z"}, y{"y"}, x{"x"}, column_share{"column_share"}, view_share{"view_share"};
    Halide::Var col{"col"}, row{"row"}, angle{"angle"};
    Halide::Var i_plane{"i_plane"};  // column-shared form: the sampling plane of in_plane, z_pair, line
};

// Which forward model is transposed: GJP's interpolation kernel, or the
// pencil beam's ray lengths (Siddon).
enum class SampleModel { gjp, pencil };

namespace ray_sample_dim {
constexpr int neighbour = 0, plane = 1, row = 2, col = 3, angle = 4;
}
// ... of the column-shared form (gjp_backward_column_shared.h).
namespace column_ray_sample_dim {
constexpr int in_plane_neighbour = 0, plane = 1, col_in_block = 2, block_pair = 3, parity = 4, angle = 5;
}
// ... in passes over chunks of planes (plane_chunk > 0).
namespace chunked_ray_sample_dim {
constexpr int in_plane_neighbour = 0, plane_in_chunk = 1, col = 2, angle = 3, chunk = 4, axis = 5;
}

// Workers share the views and, in pairs, the detector columns: a single
// view (a SART update) still keeps two workers busy. Each worker is a
// (view share, column share) pair of pure variables, so that bounds
// inference sees each ray's own column and view.
struct WorkerShares {
    int column_shares, view_shares;
    Halide::Expr columns_per_share, angles_per_share;
};

inline WorkerShares worker_shares(int workers, const Halide::Expr &cols, const Halide::Expr &n_angles) {
    WorkerShares s;
    s.column_shares = workers % 2 == 0 ? 2 : 1;
    s.view_shares = workers / s.column_shares;
    s.columns_per_share = (cols + s.column_shares - 1) / s.column_shares;
    s.angles_per_share = (n_angles + s.view_shares - 1) / s.view_shares;
    return s;
}

// backprojection = the sum of the partial volumes, over the view shares that
// hold a view only: a single view (a SART update) then neither zeroes nor
// adds the empty shares' volumes.
inline void sum_partial_volumes(GjpBackwardFuncs &b, const WorkerShares &s, const Halide::Expr &n_angles) {
    b.worker_sum = Halide::RDom(0, s.column_shares, 0, Halide::min(s.view_shares, n_angles), "worker_sum");
    b.backprojection(b.z, b.y, b.x) = 0.0f;
    b.backprojection(b.z, b.y, b.x) += b.partial_backprojection(b.z, b.y, b.x, b.worker_sum.x, b.worker_sum.y);
}

// projection(col, row, angle): the projections to backproject (any values;
// the pipeline reads inside [0, cols) x [0, rows) x [0, n_angles) only).
// volume_shape: voxels along x, y, z; geometry, voxel_size: as for the
// forward projector. model, kernel: the forward model (kernel: GJP only);
// oversample: rays per pixel along each detector axis (pencil-2x2: 2).
// workers: partial volumes summed at the end (1: none).
inline GjpBackwardFuncs define_gjp_backward(const Halide::Func &projection, const Halide::Expr detector_shape[3],
                                            const Halide::Expr volume_shape[3], const Halide::Func &geometry,
                                            const Halide::Expr voxel_size[3], SampleModel model, Kernel kernel,
                                            Beam beam, int oversample, int workers) {
    using namespace Halide;
    GjpBackwardFuncs b;
    GjpForwardFuncs rays;
    define_rays(rays, volume_shape, geometry, voxel_size, beam, /*clip_z=*/true, oversample);
    b.ray = rays.ray;
    b.col = rays.col, b.row = rays.row, b.angle = rays.angle;
    // An oversampled pixel is the mean of its rays: each ray carries its
    // share of the pixel's value.
    // (A share's tail past the last column has rays too, dropped by the
    // scatter's predicate; they read the last column's values.)
    b.ray_weight(b.col, b.row, b.angle) =
        projection(min(b.col / oversample, detector_shape[0] - 1), b.row / oversample, b.angle) *
        (b.ray(b.col, b.row, b.angle)[ray_field::step_mm] / float(oversample * oversample));

    const Expr cols = detector_shape[0] * oversample, rows = detector_shape[1] * oversample;
    const Expr &n_angles = detector_shape[2];
    const WorkerShares shares = worker_shares(workers, cols, n_angles);
    const Expr &columns_per_share = shares.columns_per_share, &angles_per_share = shares.angles_per_share;
    Expr n_max = largest_extent(volume_shape);
    b.ray_sample = RDom({{0, 4}, {0, n_max}, {0, rows}, {0, columns_per_share}, {0, angles_per_share}}, "ray_sample");
    namespace d = ray_sample_dim;
    const RVar &neighbour = b.ray_sample[d::neighbour], &i = b.ray_sample[d::plane];
    const RVar &r_row = b.ray_sample[d::row];
    // A share's tail past the last column or view adds nothing (the
    // predicate below); its view is clamped to one the geometry holds.
    Expr r_col = b.column_share * columns_per_share + b.ray_sample[d::col];
    Expr unclamped_angle = b.view_share * angles_per_share + b.ray_sample[d::angle];
    Expr a = min(unclamped_angle, n_angles - 1);

    // Each ray's own sampling range: the forward projector's operator,
    // whichever group of rays its schedule clips together.
    Expr first = b.ray(r_col, r_row, a)[ray_field::first_plane];
    Expr last = b.ray(r_col, r_row, a)[ray_field::last_plane];

    // Eq. 15's four neighbours, by index: 0 (fl, fl, fl), 1 (fl, cl, cl),
    // 2 (cl, fl, cl), 3 (cl, cl, fl); on each axis the ceiling is taken
    // where the neighbour index says so.
    Expr takes_ceil[3] = {neighbour >= 2, neighbour == 1 || neighbour == 3, neighbour == 1 || neighbour == 2};
    // Each voxel index lies in -1 .. N_k (the sampling point is clamped there).
    Expr voxel[3], weight;
    if (model == SampleModel::gjp) {
        weight = 1.0f;
        for (int k = 0; k < 3; k++) {
            AxisNeighbours n = axis_neighbours(b.ray, r_col, r_row, a, k, i, volume_shape[k], kernel);
            voxel[k] = select(takes_ceil[k], n.cl, n.fl);
            weight *= select(takes_ceil[k], n.w_cl, n.w_fl);
        }
    } else {
        // The four cells of the slab (lower or upper on each axis, the same
        // pattern as Eq. 15) and the ray's length inside each.
        SlabAxis ax[3];
        Expr lo = Expr(-0.5f), hi = Expr(0.5f);
        for (int k = 0; k < 3; k++) {
            ax[k] = slab_axis(b.ray, r_col, r_row, a, k, i, volume_shape[k]);
            voxel[k] = select(takes_ceil[k], ax[k].upper_cell, ax[k].lower_cell);
            lo = max(lo, select(takes_ceil[k], ax[k].upper_lo, ax[k].lower_lo));
            hi = min(hi, select(takes_ceil[k], ax[k].upper_hi, ax[k].lower_hi));
        }
        weight = max(hi - lo, 0.0f);
    }
    b.ray_sample.where(i >= first && i <= last && r_col < cols && unclamped_angle < n_angles);

    // The partial volumes keep the one-voxel border (coordinates -1 .. N_k),
    // so that every neighbour lands without a test; the sum leaves it out.
    // (The clamps change nothing: they tell bounds inference where the
    // scatter lands.)
    Expr vx = clamp(voxel[0], -1, volume_shape[0]);
    Expr vy = clamp(voxel[1], -1, volume_shape[1]);
    Expr vz = clamp(voxel[2], -1, volume_shape[2]);
    b.partial_backprojection(b.z, b.y, b.x, b.column_share, b.view_share) = 0.0f;
    b.partial_backprojection(vz, vy, vx, b.column_share, b.view_share) += b.ray_weight(r_col, r_row, a) * weight;
    sum_partial_volumes(b, shares, n_angles);
    return b;
}

}  // namespace gjp
