// The GJP forward-projector family: one generator, variants by GeneratorParams
// (kernel, beam) and by target (host, host-opencl). The algorithm lives in
// gjp_algorithm.h, the schedules in schedules/.
#include "Halide.h"
#include "gjp_algorithm.h"
#include "gjp_column_shared.h"
#include "../schedules/cpu_simd.h"
#include "../schedules/opencl.h"

namespace {

using namespace Halide;

class GjpForward : public Generator<GjpForward> {
public:
    GeneratorParam<gjp::Kernel> kernel{"kernel", gjp::Kernel::lin,
                                       {{"lin", gjp::Kernel::lin}, {"spl", gjp::Kernel::spl}}};
    GeneratorParam<gjp::Beam> beam{"beam", gjp::Beam::cone,
                                   {{"cone", gjp::Beam::cone}, {"parallel", gjp::Beam::parallel}}};
    // Share a detector column's in-plane work among its rows: only for scenes
    // whose rows step along z and where z never drives (gjp_column_shared.h).
    GeneratorParam<bool> column_shared{"column_shared", false};
    // The axes that may drive a ray of the scene ("xyz": any scene). A scene
    // compiled for fewer (gjp compile, from its own rays) drops the others' code.
    GeneratorParam<std::string> driving_axes{"driving_axes", "xyz"};
    // Adjacent detector rows clipped together (one sampling loop per group).
    // CPU: the vector width, so a vector of rays shares one loop; GPU: 1, so
    // every work-item's range is exact.
    GeneratorParam<int> ray_group{"ray_group", 0};  // 0: the schedule's choice
    // Schedule parameters (used by schedules/, never by the algorithm).
    GeneratorParam<int> vector_width{"vector_width", 16};
    GeneratorParam<int> tile_rows{"tile_rows", 32};
    GeneratorParam<int> tile_cols{"tile_cols", 4};

    // volume(z, y, x), rotation axis fastest, with a one-voxel zero border.
    Input<Buffer<float, 3>> volume{"volume"};
    // geometry(k, angle): per projection, the ray family in voxel-grid units.
    Input<Buffer<float, 2>> geometry{"geometry"};
    Input<float> voxel_size_x{"voxel_size_x"};
    Input<float> voxel_size_y{"voxel_size_y"};
    Input<float> voxel_size_z{"voxel_size_z"};
    // projection(col, row, angle): line integrals in mm x volume units.
    Output<Buffer<float, 3>> projection{"projection"};

    void generate() {
        // ---- ALGORITHM ----
        for (int d = 0; d < 3; d++) volume.dim(d).set_min(-1);
        Expr shape[3] = {volume.dim(2).extent() - 2, volume.dim(1).extent() - 2,
                         volume.dim(0).extent() - 2};
        Expr voxel_size[3] = {voxel_size_x, voxel_size_y, voxel_size_z};
        geometry.dim(0).set_bounds(0, gjp::ray_family::size);
        const bool gpu = get_target().has_gpu_feature();
        const int group = ray_group > 0 ? int(ray_group) : (gpu ? 1 : int(vector_width));
        const gjp::DrivingAxes may_drive = parse_driving_axes(driving_axes);
        funcs = column_shared
                    ? gjp::define_gjp_forward_column_shared(volume, shape, geometry, voxel_size, kernel, beam,
                                                            may_drive)
                    : gjp::define_gjp_forward(volume, shape, geometry, voxel_size, kernel, beam, group,
                                              may_drive);
        projection(funcs.col, funcs.row, funcs.angle) =
            funcs.projection(funcs.col, funcs.row, funcs.angle);

        // ---- ESTIMATES (S256) ----
        volume.set_estimates({{-1, 258}, {-1, 258}, {-1, 258}});
        geometry.set_estimates({{0, gjp::ray_family::size}, {0, 360}});
        voxel_size_x.set_estimate(1.0f);
        voxel_size_y.set_estimate(1.0f);
        voxel_size_z.set_estimate(1.0f);
        projection.set_estimates({{0, 256}, {0, 256}, {0, 360}});

        // ---- SCHEDULE ----
        if (auto_schedule) return;
        funcs.projection = projection;  // the output is the stage to schedule
        if (gpu) {
            gjp::schedule_opencl(funcs, {tile_rows, tile_cols});
        } else if (column_shared) {
            gjp::schedule_cpu_simd_column_shared(funcs, {vector_width});
        } else {
            gjp::schedule_cpu_simd(funcs, {vector_width});
        }
    }

private:
    gjp::GjpForwardFuncs funcs;

    static gjp::DrivingAxes parse_driving_axes(const std::string &axes) {
        gjp::DrivingAxes may_drive{false, false, false};
        for (char c : axes) {
            const size_t k = std::string("xyz").find(c);
            _halide_user_assert(k != std::string::npos) << "driving_axes: '" << c << "' is not x, y or z in '" << axes << "'";
            may_drive[k] = true;
        }
        _halide_user_assert(!axes.empty()) << "driving_axes: name at least one of x, y, z";
        return may_drive;
    }
};

}  // namespace

HALIDE_REGISTER_GENERATOR(GjpForward, gjp_forward)
