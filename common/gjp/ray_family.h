#pragma once
// The layout of the pipelines' geometry input: one "ray family" per
// projection, in voxel-grid units, shared by the generator (which reads it)
// and the runtime (which prepares it in double, runtime/src/pipeline_geometry.cpp).
//
// Every ray of the projection, pixel (col, row), is anchored on the plane
// through the volume centre normal to the central ray:
//   A(col, row) = A00 + col Au + row Av   pixel offset, normal to n
//   s(col, row) = s00 + col su + row sv   n . (pixel - source)
//   anchor      = B + (h / s) A
//   direction   = A + s n (cone),  n (parallel)
// Cone beam: the source is at anchor - (h / s) direction, the pixel at
// anchor + (1 - h / s) direction. Parallel beam: h = s00 = 1, su = sv = 0.
namespace gjp::ray_family {

constexpr int B = 0;    // 3 numbers: anchor of the family near the volume
constexpr int A00 = 3;  // 3
constexpr int Au = 6;   // 3
constexpr int Av = 9;   // 3
constexpr int n = 12;   // 3: normal of the anchor plane (cone), ray direction (parallel)
constexpr int s00 = 15;
constexpr int su = 16;
constexpr int sv = 17;
constexpr int h = 18;  // n . (volume centre - source) (cone), 1 (parallel)
constexpr int size = 19;

}  // namespace gjp::ray_family
