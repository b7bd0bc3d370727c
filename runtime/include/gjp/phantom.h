#pragma once
// Test objects rasterised on a volume grid.
#include "arrays.h"
#include "scene.h"

namespace gjp {

// The 3D modified Shepp-Logan phantom: 10 ellipsoids (densities 1, -0.8, -0.2,
// -0.2 and 0.1 x 6) in the normalised cube [-1, 1]^3 mapped onto the volume's
// box; each voxel averages supersample^3 point samples.
Volume shepp_logan(const VolumeGrid &grid, int supersample = 5);

// A solid cylinder about z of diameter and height the volume box's (the
// benchmark content), value 1 inside; supersampled like shepp_logan.
Volume cylinder(const VolumeGrid &grid, int supersample = 5);

// Planes first_plane .. first_plane + planes - 1 of the same volumes into
// `out` (planes x Ny x Nx floats, x fastest): a volume larger than memory
// written a slab at a time.
void shepp_logan_planes(const VolumeGrid &grid, int supersample, int64_t first_plane, int64_t planes, float *out);
void cylinder_planes(const VolumeGrid &grid, int supersample, int64_t first_plane, int64_t planes, float *out);

}  // namespace gjp
