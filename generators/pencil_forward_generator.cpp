// The pencil-beam forward-projector family (Siddon's intersection lengths in
// GJP's traversal, pencil_algorithm.h): variants by GeneratorParams
// (oversample, beam) and target. Inputs and output as gjp_forward's, so the
// runtime runs both families through one interface.
#include "../schedules/cpu_simd.h"
#include "../schedules/opencl.h"
#include "Halide.h"
#include "bounded_param.h"
#include "estimates.h"
#include "pencil_algorithm.h"

namespace {

using namespace Halide;

class PencilForward : public Generator<PencilForward> {
public:
    GeneratorParam<gjp::Beam> beam{
        "beam", gjp::Beam::cone, {{"cone", gjp::Beam::cone}, {"parallel", gjp::Beam::parallel}}};
    // Rays per pixel along each detector axis: 1 (pencil), 2 (pencil-2x2).
    gjp::BoundedParam<int> oversample{"oversample", 1, 1, 4};
    gjp::BoundedParam<int> ray_group{"ray_group", 0, 0, 256};  // 0: the schedule's choice
    // 0: the target's natural width (floats_per_vector, schedules/cpu_simd.h).
    gjp::BoundedParam<int> vector_width{"vector_width", 0, 0, 64};
    gjp::BoundedParam<int> tile_rows{"tile_rows", 32, 1, 1024};
    gjp::BoundedParam<int> tile_cols{"tile_cols", 4, 1, 1024};

    Input<Buffer<float, 3>> volume{"volume"};      // (z, y, x), zero border
    Input<Buffer<float, 2>> geometry{"geometry"};  // (k, angle), ray_family.h
    Input<float> voxel_size_x{"voxel_size_x"};
    Input<float> voxel_size_y{"voxel_size_y"};
    Input<float> voxel_size_z{"voxel_size_z"};
    Output<Buffer<float, 3>> projection{"projection"};  // (col, row, angle)

    void generate() {
        gjp::require_in_range(oversample, ray_group, vector_width, tile_rows, tile_cols);

        // ---- ALGORITHM ----
        for (int d = 0; d < 3; d++) volume.dim(d).set_min(-1);
        Expr shape[3] = {volume.dim(2).extent() - 2, volume.dim(1).extent() - 2, volume.dim(0).extent() - 2};
        Expr voxel_size[3] = {voxel_size_x, voxel_size_y, voxel_size_z};
        geometry.dim(0).set_bounds(0, gjp::ray_family::size);
        const bool gpu = get_target().has_gpu_feature();
        const int width = gjp::floats_per_vector(get_target(), vector_width);
        const int group = ray_group > 0 ? int(ray_group) : (gpu ? 1 : width);
        funcs = gjp::define_pencil_forward(volume, shape, geometry, voxel_size, beam, oversample, group);
        projection(funcs.col, funcs.row, funcs.angle) = funcs.projection(funcs.col, funcs.row, funcs.angle);

        // ---- ESTIMATES (S256) ----
        const gjp::SceneEstimate scene;
        volume.set_estimates(gjp::bordered_volume_estimate(scene));
        geometry.set_estimates(gjp::geometry_estimate(scene, gjp::ray_family::size));
        gjp::estimate_unit_voxels(voxel_size_x, voxel_size_y, voxel_size_z);
        projection.set_estimates(gjp::projection_estimate(scene));

        // ---- SCHEDULE ----
        if (auto_schedule) return;
        // GJP's schedules fit: the same Funcs, ray and ray_sum over the
        // (finer) grid of rays, computed per vector of pixels or work-item.
        funcs.projection = projection;
        if (gpu) {
            gjp::schedule_opencl(funcs, {tile_rows, tile_cols});
        } else {
            gjp::schedule_cpu_simd(funcs, {width});
        }
    }

private:
    gjp::GjpForwardFuncs funcs;
};

}  // namespace

HALIDE_REGISTER_GENERATOR(PencilForward, pencil_forward)
