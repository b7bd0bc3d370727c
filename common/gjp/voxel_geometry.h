#pragma once
// The voxel-driven backprojector's per-projection table, shared by its
// generator (generators/voxel_driven.h) and the runtime that prepares it in
// double and rounds it once (runtime/src/voxel_driven.cpp): in voxel-grid
// units (voxel centres at integer (x, y, z)), four rows of four; dot each
// with (x, y, z, 1).
namespace gjp::voxel_geometry {
constexpr int col_h = 0;      // col * w
constexpr int row_h = 4;      // row * w
constexpr int w = 8;          // the homogeneous coordinate (1 for parallel beams)
constexpr int distance = 12;  // U / SOD: voxel depth along the central ray over the centre's
constexpr int size = 16;
}  // namespace gjp::voxel_geometry
