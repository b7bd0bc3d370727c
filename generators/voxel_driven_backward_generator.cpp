// The voxel-driven backprojector (a gather; generators/voxel_driven.h). The
// same generator serves cone and parallel beams: the runtime's geometry
// table carries the difference (w = 1 and distance = 1 for parallel beams).
#include "../schedules/voxel_driven_cpu_simd.h"
#include "../schedules/voxel_driven_opencl.h"
#include "Halide.h"
#include "bounded_param.h"
#include "estimates.h"
#include "voxel_driven.h"

namespace {

using namespace Halide;

class VoxelDrivenBackward : public Generator<VoxelDrivenBackward> {
public:
    // The column-shared form (CPU) for scenes whose voxel lines along z each
    // project into one detector column (voxel_driven.h).
    GeneratorParam<bool> column_shared{"column_shared", false};
    // Schedule parameters (used by schedules/, never by the algorithm).
    // 0: the target's natural width (floats_per_vector, schedules/cpu_simd.h).
    gjp::BoundedParam<int> vector_width{"vector_width", 0, 0, 64};
    gjp::BoundedParam<int> tile_z{"tile_z", 32, 1, 1024};
    gjp::BoundedParam<int> tile_y{"tile_y", 4, 1, 1024};

    // projection(col, row, angle), as the forward projectors write it.
    Input<Buffer<float, 3>> projection{"projection"};
    // geometry(k, angle): per projection, 16 numbers (voxel_geometry).
    Input<Buffer<float, 2>> geometry{"geometry"};
    // volume(z, y, x): the rotation axis fastest, as the forward projectors
    // read it and the matched backprojectors write it (no border). For a
    // circular scan a vector of voxels along z projects into one detector
    // column at consecutive rows, the closest reads this gather can have.
    // (The x-fastest layout was not measured.) The output's extents are
    // the volume's shape.
    Output<Buffer<float, 3>> volume{"volume"};

    void generate() {
        gjp::require_in_range(vector_width, tile_z, tile_y);

        // ---- ALGORITHM ----
        geometry.dim(0).set_bounds(0, gjp::voxel_geometry::size);
        geometry.dim(1).set_bounds(0, projection.dim(2).extent());
        const bool gpu = get_target().has_gpu_feature();
        _halide_user_assert(!column_shared || !gpu) << "column_shared: the voxel-driven form on the CPU only";
        funcs = gjp::define_voxel_driven_backward(projection, projection.dim(0).extent(), projection.dim(1).extent(),
                                                  projection.dim(2).extent(), geometry, column_shared);
        volume(funcs.z, funcs.y, funcs.x) = funcs.backprojection(funcs.z, funcs.y, funcs.x);

        // ---- ESTIMATES (S256) ----
        const gjp::SceneEstimate scene;
        projection.set_estimates(gjp::projection_estimate(scene));
        geometry.set_estimates(gjp::geometry_estimate(scene, gjp::voxel_geometry::size));
        volume.set_estimates(gjp::volume_estimate(scene));

        // ---- SCHEDULE ----
        if (auto_schedule) return;
        if (gpu) {
            gjp::schedule_voxel_driven_opencl(funcs, volume, {tile_z, tile_y});
        } else {
            gjp::schedule_voxel_driven_cpu_simd(funcs, volume, {gjp::floats_per_vector(get_target(), vector_width)},
                                                column_shared);
        }
    }

private:
    gjp::VoxelDrivenFuncs funcs;
};

}  // namespace

HALIDE_REGISTER_GENERATOR(VoxelDrivenBackward, voxel_driven_backward)
