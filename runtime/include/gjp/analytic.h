#pragma once
// Exact line integrals of the 3D modified Shepp-Logan phantom, for the phantom
// as gjp::shepp_logan rasterises it: the normalised cube [-1, 1]^3 mapped onto
// the volume box (centred at grid.offset, extent shape[k] * spacing[k] mm per
// axis), the ellipsoids of modified_shepp_logan() placed and rotated as
// inside() tests them (shepp_logan_table.h).
//
// A line integral is the sum over the ellipsoids of density x chord length in
// mm, the chord found by solving the line's quadratic in the ellipsoid's frame
// in double. Values are in the units of the projectors' output (line integrals
// in mm times the volume's values).
#include <array>
#include <vector>

#include "arrays.h"
#include "scene.h"
#include "shepp_logan_table.h"

namespace gjp {

// Length (in the units of r) of the part of the line a + t r that lies in the
// ellipsoid e, with a, r given in e's normalised coordinates (the frame of
// inside()); `segment`: only t in [0, 1]. 0 when the line misses or touches.
double ellipsoid_chord(const Ellipsoid &e, const std::array<double, 3> &a, const std::array<double, 3> &r,
                       bool segment);

// The integral of the phantom along the world line a_mm + t r_mm (mm);
// `segment`: only t in [0, 1] (a cone-beam ray from the source a to a pixel
// a + r), else the whole line (a parallel-beam ray). The phantom is clipped
// to the volume box, as the rasteriser samples only inside it (the table's
// ellipsoids lie inside the cube, so this changes nothing for it).
double analytic_ray_integral(const VolumeGrid &grid, const std::array<double, 3> &a_mm,
                             const std::array<double, 3> &r_mm, bool segment);
// The same for any list of ellipsoids in normalised coordinates.
double analytic_ray_integral(const VolumeGrid &grid, const std::array<double, 3> &a_mm,
                             const std::array<double, 3> &r_mm, bool segment, const std::vector<Ellipsoid> &ellipsoids);

// The scene's projections of the phantom on its volume grid: each detector
// pixel averages subpixels x subpixels rays through the points at offsets
// ((j + 0.5) / K - 0.5) u and v around its centre (cone: segments from the
// source to those points; parallel: lines along the beam through them).
// OpenMP over projections. Throws Error for subpixels < 1 or an invalid scene.
Projections analytic_projections(const Scene &scene, int subpixels = 8);

}  // namespace gjp
