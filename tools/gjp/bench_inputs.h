#pragma once
// The inputs of gjp bench, made once per scene and kept in its output folder:
// the Shepp-Logan phantom and its analytic projections.
#include <string>

#include "gjp/arrays.h"
#include "gjp/scene.h"

namespace gjp::cli::bench {

// Analytic projections (8 x 8 rays per pixel) of the phantom, cached in dir.
Projections cached_analytic(const Scene &s, const std::string &dir);
// The phantom rasterised with 5^3 samples per voxel, cached likewise.
Volume cached_phantom(const Scene &s, const std::string &dir);

}  // namespace gjp::cli::bench
