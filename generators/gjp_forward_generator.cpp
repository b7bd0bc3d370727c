// The GJP forward-projector family: one generator, variants by GeneratorParams
// (kernel, beam) and by target (host, host-opencl). The algorithm lives in
// gjp_algorithm.h, the schedules in schedules/.
#include "../schedules/column_planes.h"
#include "../schedules/cpu_simd.h"
#include "../schedules/gather_instructions.h"
#include "../schedules/opencl.h"
#include "../schedules/plane_prefetch.h"
#include "Halide.h"
#include "bounded_param.h"
#include "estimates.h"
#include "gjp_algorithm.h"
#include "gjp_column_shared.h"
#include "volume_layout.h"

namespace {

using namespace Halide;

class GjpForward : public Generator<GjpForward> {
public:
    GeneratorParam<gjp::Kernel> kernel{
        "kernel", gjp::Kernel::lin, {{"lin", gjp::Kernel::lin}, {"spl", gjp::Kernel::spl}}};
    GeneratorParam<gjp::Beam> beam{
        "beam", gjp::Beam::cone, {{"cone", gjp::Beam::cone}, {"parallel", gjp::Beam::parallel}}};
    // Share a detector column's in-plane work among its rows: only for scenes
    // whose rows step along z and where z never drives (gjp_column_shared.h).
    GeneratorParam<bool> column_shared{"column_shared", false};
    // Column-shared form: sampling planes whose z neighbours come from one
    // window (0: a gather per row and plane). The runtime checks the scene
    // against the built-in block (column_shared_blocks.h).
    gjp::BoundedParam<int> plane_block{"plane_block", gjp::column_shared_plane_block, 0, 8};
    // The axes that may drive a ray of the scene ("xyz": any scene). A scene
    // compiled for fewer (gjp compile, from its own rays) drops the others' code.
    GeneratorParam<std::string> driving_axes{"driving_axes", "xyz"};
    // Adjacent detector rows clipped together (one sampling loop per group).
    // CPU: the vector width, so a vector of rays shares one loop; GPU: the
    // rays of a work-item (1: every work-item's range is exact).
    gjp::BoundedParam<int> ray_group{"ray_group", 0, 0, 256};  // 0: the schedule's choice
    // Schedule parameters (used by schedules/, never by the algorithm).
    // 0: the target's natural width (floats_per_vector, schedules/cpu_simd.h).
    gjp::BoundedParam<int> vector_width{"vector_width", 0, 0, 64};
    gjp::BoundedParam<int> tile_rows{"tile_rows", 32, 1, 1024};
    gjp::BoundedParam<int> tile_cols{"tile_cols", 4, 1, 1024};
    // OpenCL: adjacent rows per work-item as one vector (1: one ray each;
    // schedules/opencl.h).
    gjp::BoundedParam<int> rays_per_work_item{"rays_per_work_item", 1, 1, 16};
    // Tuning knobs (gjp tune): sampling planes unrolled per loop iteration;
    // how a column's vectors of rows walk the planes (schedules/cpu_simd.h);
    // what the CPU schedule runs in parallel; the stored volume's dimension
    // order; the scene size N and the number of projections of the estimates
    // (S<N>) that the autoschedulers read.
    gjp::BoundedParam<int> unroll{"unroll", 1, 1, 8};
    // Generic CPU form: read the neighbours with gather instructions where
    // the target has them (schedules/gather_instructions.h). Off by default:
    // slower than Halide's scalar loads on the AMD Zen 5 VM (measured there),
    // a knob of gjp tune's sweep for the CPUs where gathers are fast.
    GeneratorParam<bool> gathers{"gathers", false};
    // Generic CPU form of a scene where z never drives (driving_axes without
    // z): each z pair of voxels read with one 64-bit load per lane where the
    // target has the instructions (schedules/gather_instructions.h).
    GeneratorParam<bool> z_pairs{"z_pairs", true};
    // Column-shared gather form: each vector of rows reads its z window of
    // the line with dense loads and permutes where the target has them
    // (schedules/gather_instructions.h).
    GeneratorParam<bool> line_windows{"line_windows", true};
    // Column-shared gather form: prefetch the volume lines of the sampling
    // plane this many planes ahead (0: none; schedules/plane_prefetch.h).
    gjp::BoundedParam<int> prefetch_planes{"prefetch_planes", 4, 0, 64};
    // Column-shared gather form: its plane loop over the column's own planes
    // (schedules/column_planes.h); off, over every plane of the volume.
    GeneratorParam<bool> column_planes{"column_planes", true};
    GeneratorParam<gjp::ParallelSplit> parallel{
        "parallel",
        gjp::ParallelSplit::projections,
        {{"projections", gjp::ParallelSplit::projections}, {"columns", gjp::ParallelSplit::columns}}};
    GeneratorParam<gjp::RowWalk> walk{"walk",
                                      gjp::RowWalk::each_vector,
                                      {{"vectors", gjp::RowWalk::each_vector}, {"column", gjp::RowWalk::whole_column}}};
    GeneratorParam<gjp::VolumeLayout> volume_layout{
        "volume_layout",
        gjp::VolumeLayout::z_fastest,
        {{"z_fastest", gjp::VolumeLayout::z_fastest}, {"x_fastest", gjp::VolumeLayout::x_fastest}}};
    gjp::BoundedParam<int> estimate_size{"estimate_size", 256, 1, 65536};
    gjp::BoundedParam<int> estimate_angles{"estimate_angles", 360, 1, 100000};

    // The volume with a one-voxel zero border, named and ordered by
    // volume_layout (volume_layout.h): volume(z, y, x) by default, rotation
    // axis fastest; added in configure() because its name depends on the layout.
    Input<Buffer<float, 3>> *volume = nullptr;
    // geometry(k, angle): per projection, the ray family in voxel-grid units.
    Input<Buffer<float, 2>> geometry{"geometry"};
    Input<float> voxel_size_x{"voxel_size_x"};
    Input<float> voxel_size_y{"voxel_size_y"};
    Input<float> voxel_size_z{"voxel_size_z"};
    // projection(col, row, angle): line integrals in mm x volume units.
    Output<Buffer<float, 3>> projection{"projection"};

    void configure() { volume = add_input<Buffer<float, 3>>(gjp::volume_input_name(volume_layout)); }

    void generate() {
        gjp::require_in_range(plane_block, ray_group, vector_width, tile_rows, tile_cols, rays_per_work_item, unroll,
                              prefetch_planes, estimate_size, estimate_angles);

        // ---- ALGORITHM ----
        // The one-voxel zero border: coordinates -1 .. N. (The column-shared
        // form takes more zero slices below z = -1, column_shared_blocks.h.)
        const int z_dim = gjp::stored_dim(volume_layout, 2);
        for (int d = 0; d < 3; d++)
            if (!(column_shared && d == z_dim)) volume->dim(d).set_min(-1);
        Expr shape[3];
        for (int k = 0; k < 3; k++) shape[k] = volume->dim(gjp::stored_dim(volume_layout, k)).max();
        const Func volume_zyx = gjp::volume_as_zyx(*volume, volume_layout);
        Expr voxel_size[3] = {voxel_size_x, voxel_size_y, voxel_size_z};
        geometry.dim(0).set_bounds(0, gjp::ray_family::size);
        const bool gpu = get_target().has_gpu_feature();
        // (Autoschedulers: no group range, gjp_algorithm.h says why.)
        const int width = gjp::floats_per_vector(get_target(), vector_width);
        const int group = auto_schedule ? 0 : ray_group > 0 ? int(ray_group) : (gpu ? int(rays_per_work_item) : width);
        const gjp::DrivingAxes may_drive = parse_driving_axes(driving_axes);
        // The runtime admits scenes by the built-in block; a smaller one is
        // exact wherever that one is.
        _halide_user_assert(plane_block == 0 || (plane_block >= 2 && plane_block <= gjp::column_shared_plane_block))
            << "plane_block: 0, or 2 .. " << gjp::column_shared_plane_block << ", not " << int(plane_block);
        gjp::VoxelRead read;
        if (cpu_simd_schedule() && !column_shared && gathers) read = gathered_reads();
        gjp::ZPairRead read_z_pair;
        if (cpu_simd_schedule() && !column_shared && z_pairs && !may_drive[2] && z_dim == 0)
            read_z_pair = gathered_z_pairs();
        funcs = column_shared ? gjp::define_gjp_forward_column_shared(volume_zyx, shape, geometry, voxel_size, kernel,
                                                                      beam, may_drive, plane_block)
                              : gjp::define_gjp_forward(volume_zyx, shape, geometry, voxel_size, kernel, beam, group,
                                                        may_drive, read, read_z_pair);
        projection(funcs.col, funcs.row, funcs.angle) = funcs.projection(funcs.col, funcs.row, funcs.angle);

        // ---- ESTIMATES (S<estimate_size>, default S256) ----
        const gjp::SceneEstimate scene{estimate_size, estimate_angles};
        volume->set_estimates(gjp::bordered_volume_estimate(scene));
        geometry.set_estimates(gjp::geometry_estimate(scene, gjp::ray_family::size));
        gjp::estimate_unit_voxels(voxel_size_x, voxel_size_y, voxel_size_z);
        projection.set_estimates(gjp::projection_estimate(scene));

        // ---- SCHEDULE ----
        if (auto_schedule) return;
        funcs.projection = projection;  // the output is the stage to schedule
        if (gpu && column_shared) {
            gjp::schedule_opencl_column_shared(funcs, {tile_rows, tile_cols, unroll, rays_per_work_item});
        } else if (gpu) {
            gjp::schedule_opencl(funcs, {tile_rows, tile_cols, unroll, rays_per_work_item});
        } else if (column_shared) {
            if (plane_block > 0) gjp::schedule_cpu_simd_plane_blocks(funcs, {width}, plane_block);
            else gjp::schedule_cpu_simd_column_shared(funcs, {width});
        } else {
            gjp::schedule_cpu_simd(funcs, {width, unroll, parallel, walk});
        }
    }

    // After generate (the pipeline exists then): the gather schedule's rows
    // read the line through windows where the target has the instructions.
    void schedule() {
        const bool gather_schedule = cpu_simd_schedule() && column_shared && plane_block == 0;
        // The plane loop over the column's own planes only, before the
        // prefetch, which keeps to the loop it finds.
        if (gather_schedule && column_planes)
            get_pipeline().add_custom_lowering_pass(
                new gjp::PlanesOfTheColumn(funcs.ray_sum.name(), funcs.plane.x.name()));
        if (gather_schedule && line_windows && link_gather_instructions())
            get_pipeline().add_custom_lowering_pass(new gjp::LineWindowReads(funcs.line.name()));
        if (gather_schedule && prefetch_planes > 0)
            get_pipeline().add_custom_lowering_pass(
                new gjp::PrefetchPlanesAhead(funcs.line.name(), volume->name(), funcs.plane.x.name(), prefetch_planes));
    }

private:
    gjp::GjpForwardFuncs funcs;

    // One of the hand-written CPU-SIMD schedules (schedules/cpu_simd.h).
    bool cpu_simd_schedule() const { return !get_target().has_gpu_feature() && !auto_schedule; }

    bool link_gather_instructions() { return gjp::link_gather_instructions(get_target(), *get_externs_map()); }

    // The neighbour reads as gather instructions; none (the plain call)
    // where the target has no gather.
    gjp::VoxelRead gathered_reads() {
        if (!link_gather_instructions()) return {};
        const ImageParam stored = *volume;
        const std::array<int, 3> dims = stored_dims();
        return [stored, dims](const Expr &x, const Expr &y, const Expr &z) {
            return gjp::gathered_voxel(stored, dims.data(), x, y, z);
        };
    }

    // Both voxels of a z pair in one read; none (the plain calls) where the
    // target has no such read.
    gjp::ZPairRead gathered_z_pairs() {
        if (!link_gather_instructions()) return {};
        const ImageParam stored = *volume;
        const std::array<int, 3> dims = stored_dims();
        return [stored, dims](const Expr &x, const Expr &y, const Expr &fl, const Expr &w_fl, const Expr &,
                              const Expr &w_cl) {
            return gjp::gathered_z_pair(stored, dims.data(), x, y, fl, w_fl, w_cl);
        };
    }

    // The stored volume's dimension of each axis x, y, z (volume_layout).
    std::array<int, 3> stored_dims() const {
        std::array<int, 3> dims;
        for (int k = 0; k < 3; k++) dims[k] = gjp::stored_dim(volume_layout, k);
        return dims;
    }

    static gjp::DrivingAxes parse_driving_axes(const std::string &axes) {
        gjp::DrivingAxes may_drive{false, false, false};
        for (char c : axes) {
            const size_t k = std::string("xyz").find(c);
            _halide_user_assert(k != std::string::npos)
                << "driving_axes: '" << c << "' is not x, y or z in '" << axes << "'";
            may_drive[k] = true;
        }
        _halide_user_assert(!axes.empty()) << "driving_axes: name at least one of x, y, z";
        return may_drive;
    }
};

}  // namespace

HALIDE_REGISTER_GENERATOR(GjpForward, gjp_forward)
