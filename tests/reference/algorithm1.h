#pragma once
// An independent, plain C++ double-precision implementation of Algorithm 1 of
// Dittmann 2016 (the Generalized Joseph Projector), written from the paper
// and docs/conventions.md only: it shares no code with the Halide generators nor with
// the runtime's grid conversion (pipeline_geometry). Its purpose is to be
// obviously correct, not fast: one ray at a time, an explicit in-bounds test
// per voxel read (the zero exterior), OpenMP over projections.
#include <array>
#include <string>

#include "gjp/arrays.h"
#include "gjp/scene.h"
#include "gjp/variant_kinds.h"

namespace gjp::reference {

enum class Kernel { lin, spl };

// "gjp-lin" -> lin, "gjp-spl" -> spl; throws std::invalid_argument otherwise.
Kernel parse_kernel(Model model);

// w_lin(d) = 1 - d, w_spl(d) = 1 - 3 d^2 + 2 d^3 (Eqs. 13, 14).
double kernel_weight(Kernel kernel, double d);

// World point (mm) -> grid coordinates (voxel centres at integers):
// g_k = (P_k - offset_k) / spacing_k + (N_k - 1) / 2.
std::array<double, 3> point_to_grid(const VolumeGrid &grid, const std::array<double, 3> &p_mm);
// Direction (mm) -> grid units: d_k / spacing_k.
std::array<double, 3> direction_to_grid(const VolumeGrid &grid, const std::array<double, 3> &d_mm);

// Centre (mm) of pixel (row, col) of view `angle`, from the geometry row:
// d + (col - (cols-1)/2) u + (row - (rows-1)/2) v.
std::array<double, 3> pixel_centre_mm(const Scene &scene, int64_t angle, int64_t row, int64_t col);

// One ray in grid units. `segment` = true (cone beam): only sampling points
// with t = (i - a_m) / r_m in [0, 1] (between a and a + r) count; false
// (parallel beam): the whole line. Returns the line integral in mm.
double ray_integral_grid(const Volume &volume, const VolumeGrid &grid, const std::array<double, 3> &a,
                         const std::array<double, 3> &r, bool segment, Kernel kernel);

// One ray given in mm: a point `a_mm` and a direction `r_mm`. Cone beam
// (segment = true): a_mm is the source and a_mm + r_mm the pixel centre.
double ray_integral_mm(const Volume &volume, const VolumeGrid &grid, const std::array<double, 3> &a_mm,
                       const std::array<double, 3> &r_mm, bool segment, Kernel kernel);

// The value of pixel (angle, row, col) of the scene.
double reference_pixel(const Volume &volume, const Scene &scene, int64_t angle, int64_t row, int64_t col,
                       Kernel kernel);

// All projections of the scene (angle, row, col; column fastest).
// model: gjp_lin or gjp_spl. Checks only that the volume's shape matches.
Projections reference_forward(const Volume &volume, const Scene &scene, Model model);

}  // namespace gjp::reference

namespace gjp {
using reference::reference_forward;
}
