#pragma once
// The column-shared form's blocks of sampling planes (gjp_column_shared.h),
// shared by the generator and by the runtime, which checks the condition on
// a scene's rays (runtime/src/scene_analysis.cpp).
namespace gjp {

// Sampling planes per block: the SIMD lanes of the per-row z interpolation.
constexpr int column_shared_plane_block = 8;

// z values per tile of the in-plane line: the last tile of a column is moved
// inwards (never guarded), so it may start up to z_tile - 1 voxels below the
// volume's border; the runtime adds that many zero slices below it.
constexpr int column_shared_z_tile = 16;
constexpr int column_shared_low_z_margin = column_shared_z_tile - 1;

// The form is exact where z moves less than one voxel across a block:
// |rt_z| (block - 1) < 1, with rt_z = r_z / r_m the z increment per plane.
// (A margin keeps float rounding in the pipeline on the safe side.)
constexpr double column_shared_largest_z_increment(int plane_block) {
    return 0.99 / double(plane_block - 1);
}

}  // namespace gjp
