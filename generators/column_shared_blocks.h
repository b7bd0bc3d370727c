#pragma once
// The column-shared form's blocks of sampling planes (gjp_column_shared.h),
// shared by the generator and by the runtime, which checks the condition on
// a scene's rays (runtime/src/scene_analysis.cpp).
namespace gjp {

// Sampling planes per block: the SIMD lanes of the per-row z interpolation.
constexpr int column_shared_plane_block = 8;

// The form is exact where z moves less than one voxel across a block:
// |rt_z| (block - 1) < 1, with rt_z = r_z / r_m the z increment per plane.
// (A margin keeps float rounding in the pipeline on the safe side.)
constexpr double column_shared_largest_z_increment(int plane_block) {
    return 0.99 / double(plane_block - 1);
}

}  // namespace gjp
