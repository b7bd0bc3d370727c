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
#include "Halide.h"
#include "gjp_algorithm.h"

namespace gjp {

struct GjpBackwardFuncs {
    // The rays of the forward projector (define_rays): the same Tuple.
    Halide::Func ray{"ray"};
    // Per ray: the projection value times the step length |rt| in mm, the
    // factor every one of its sampling points scatters.
    Halide::Func ray_weight{"ray_weight"};
    // partial_backprojection(z, y, x, worker): the backprojection of the
    // projections of one worker (angles worker * angles_per_worker + ...).
    // One worker: a single scatter target (the schedule adds atomically).
    Halide::Func partial_backprojection{"partial_backprojection"};
    // backprojection(z, y, x): the sum of the workers' partial volumes.
    Halide::Func backprojection{"backprojection"};
    // The scatter's domain: Eq. 15 neighbour, sampling plane, detector row,
    // detector column, angle within the worker (innermost first).
    Halide::RDom ray_sample;
    Halide::RDom worker_sum;
    Halide::Var z{"z"}, y{"y"}, x{"x"}, worker{"worker"};
    Halide::Var col{"col"}, row{"row"}, angle{"angle"};
};

namespace ray_sample_dim {
constexpr int neighbour = 0, plane = 1, row = 2, col = 3, angle = 4;
}

// projection(col, row, angle): the projections to backproject (any values;
// the pipeline reads inside [0, cols) x [0, rows) x [0, n_angles) only).
// volume_shape: voxels along x, y, z; geometry, voxel_size: as for the
// forward projector. workers: partial volumes summed at the end (1: none).
inline GjpBackwardFuncs define_gjp_backward(const Halide::Func &projection,
                                            const Halide::Expr detector_shape[3],
                                            const Halide::Expr volume_shape[3],
                                            const Halide::Func &geometry,
                                            const Halide::Expr voxel_size[3], Kernel kernel,
                                            Beam beam, int workers) {
    using namespace Halide;
    GjpBackwardFuncs b;
    GjpForwardFuncs rays;
    define_rays(rays, volume_shape, geometry, voxel_size, beam);
    b.ray = rays.ray;
    b.col = rays.col, b.row = rays.row, b.angle = rays.angle;
    b.ray_weight(b.col, b.row, b.angle) =
        projection(b.col, b.row, b.angle) * b.ray(b.col, b.row, b.angle)[ray_field::step_mm];

    const Expr &cols = detector_shape[0], &rows = detector_shape[1], &n_angles = detector_shape[2];
    Expr angles_per_worker = (n_angles + workers - 1) / workers;
    Expr n_max = largest_extent(volume_shape);
    b.ray_sample = RDom({{0, 4}, {0, n_max}, {0, rows}, {0, cols}, {0, angles_per_worker}}, "ray_sample");
    namespace d = ray_sample_dim;
    const RVar &neighbour = b.ray_sample[d::neighbour], &i = b.ray_sample[d::plane];
    const RVar &r_row = b.ray_sample[d::row], &r_col = b.ray_sample[d::col];
    // The last worker's tail past n_angles reads a valid angle and adds nothing.
    Expr unclamped_angle = b.worker * angles_per_worker + b.ray_sample[d::angle];
    Expr a = min(unclamped_angle, n_angles - 1);

    // Each ray's own sampling range: the forward projector's operator,
    // whichever group of rays its schedule clips together.
    Expr first = b.ray(r_col, r_row, a)[ray_field::first_plane];
    Expr last = b.ray(r_col, r_row, a)[ray_field::last_plane];

    // Eq. 15's four neighbours, by index: 0 (fl, fl, fl), 1 (fl, cl, cl),
    // 2 (cl, fl, cl), 3 (cl, cl, fl); on each axis the ceiling is taken
    // where the neighbour index says so.
    Expr takes_ceil[3] = {neighbour >= 2, neighbour == 1 || neighbour == 3,
                          neighbour == 1 || neighbour == 2};
    Expr voxel[3], weight = 1.0f;
    for (int k = 0; k < 3; k++) {
        AxisNeighbours n = axis_neighbours(b.ray, r_col, r_row, a, k, i, volume_shape[k], kernel);
        // In -1 .. N_k: axis_neighbours clamps the sampling point there.
        voxel[k] = select(takes_ceil[k], n.cl, n.fl);
        weight *= select(takes_ceil[k], n.w_cl, n.w_fl);
    }
    b.ray_sample.where(i >= first && i <= last && unclamped_angle < n_angles);

    // The partial volumes keep the one-voxel border (coordinates -1 .. N_k),
    // so that every neighbour lands without a test; the sum leaves it out.
    // (The clamps change nothing: they tell bounds inference where the
    // scatter lands.)
    Expr vx = clamp(voxel[0], -1, volume_shape[0]);
    Expr vy = clamp(voxel[1], -1, volume_shape[1]);
    Expr vz = clamp(voxel[2], -1, volume_shape[2]);
    b.partial_backprojection(b.z, b.y, b.x, b.worker) = 0.0f;
    b.partial_backprojection(vz, vy, vx, b.worker) += b.ray_weight(r_col, r_row, a) * weight;

    b.worker_sum = RDom(0, workers, "worker_sum");
    b.backprojection(b.z, b.y, b.x) = 0.0f;
    b.backprojection(b.z, b.y, b.x) += b.partial_backprojection(b.z, b.y, b.x, b.worker_sum);
    return b;
}

}  // namespace gjp
