#pragma once
// The column-shared form's blocks of sampling planes (gjp_column_shared.h),
// shared by the generator and by the runtime, which checks the condition on
// a scene's rays (runtime/src/scene_analysis.cpp).
namespace gjp {

// Sampling planes per block: the SIMD lanes of the per-row z interpolation.
// The largest block, and the built-ins' default; smaller blocks admit wider
// cones (below); the built-ins carry 8 and 4, and the gather per row and
// plane (plane_block 0) for any cone (variants/CMakeLists.txt).
constexpr int column_shared_plane_block = 8;

// z values per tile of the in-plane line: the last tile of a column is moved
// inwards (never guarded), so it may start up to z_tile - 1 voxels below the
// volume's border; the runtime adds that many zero slices below it.
constexpr int column_shared_z_tile = 16;
constexpr int column_shared_low_z_margin = column_shared_z_tile - 1;

// The form is exact where z moves less than one voxel across a block:
// |rt_z| (block - 1) < 1, with rt_z = r_z / r_m the z increment per plane.
// (A margin keeps float rounding in the pipeline on the safe side.) A full
// cone of 2 t degrees about z moves z by up to tan(t) / cos(45 deg) per plane:
// block 8 admits cones to about 11 degrees, 4 to 26, 2 to 70.
// plane_block 0 (a gather per row and plane, and the transpose): any
// increment under 1, where z never drives.
constexpr double column_shared_largest_z_increment(int plane_block) {
    return plane_block >= 2 ? 0.99 / double(plane_block - 1) : 1.0;
}

}  // namespace gjp

namespace gjp {

// The column-shared transpose (gjp_backward_column_shared.h) adds blocks of
// this many detector columns into one volume, the blocks of one parity
// (even, then odd) in parallel. Two columns of one view touch the same voxel
// line only where their in-plane lines come within 2 voxels of each other
// (each sample touches voxels within 1 of its line), so same-parity blocks,
// at least column_block + 1 columns apart, never race where the scene's
// columns that far apart stay 2 voxels apart everywhere in the volume: the
// runtime checks that (scene_analysis.h: column_gap).
constexpr int column_shared_backward_column_block = 8;

}  // namespace gjp

namespace gjp {

// The CPU column-shared forward schedules order their tasks by the volume's
// size (schedules/cpu_simd.h: schedule_a_column_at_a_time): past this many
// voxels, a block of columns goes through all views in turn. Here so that
// the tests can take volumes on either side of it.
constexpr long long column_shared_cached_volume_voxels = 1LL << 22;  // 16 MiB of floats

}  // namespace gjp
