#pragma once
// An independent, plain C++ double-precision pencil-beam projector: Siddon's
// algorithm (1985) as published, the parametric crossings of the ray with
// every voxel boundary plane, sorted and merged, each piece's length
// credited to the voxel holding its midpoint. Written from the paper's
// description, sharing no code with the generators (pencil_algorithm.h uses
// the slab form instead). Obvious, not fast.
#include <array>
#include <string>

#include "algorithm1.h"

namespace gjp::reference {

// Line integral (mm x volume units) along a ray in grid units: a point `a`
// and direction `r`; segment = true (cone): only a + t r, t in [0, 1].
double siddon_ray_grid(const Volume &volume, const VolumeGrid &grid, const std::array<double, 3> &a,
                       const std::array<double, 3> &r, bool segment);

// All projections of the scene. model: "pencil" (one ray through each pixel
// centre) or "pencil-2x2" (rays through the pixel's quarter points (+-1/4,
// +-1/4) in pixel units, averaged). Throws std::invalid_argument otherwise.
Projections siddon_forward(const Volume &volume, const Scene &scene, Model model);

// The reference of any model: Algorithm 1 for gjp-*, Siddon for pencil*.
bool knows_model(Model model);
Projections reference_forward_any(const Volume &volume, const Scene &scene, Model model);

}  // namespace gjp::reference
