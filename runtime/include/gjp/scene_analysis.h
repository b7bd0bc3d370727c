#pragma once
// What a scene's own rays need of a pipeline: which driving axes occur, and
// whether the rows of each detector column share their in-plane line (the
// condition of the column-shared form, generators/gjp_column_shared.h).
// Decided from the prepared float geometry, exactly as the pipelines see it.
#include <array>

#include "scene.h"

namespace gjp {

struct SceneTraits {
    std::array<bool, 3> drives{false, false, false};  // axis k drives some ray
    // Every column's rays share the in-plane line (v parallel to z and the
    // anchor plane's normal in the x-y plane), z never drives, and z moves
    // less than a voxel over a block of sampling planes (the column-shared
    // form's conditions, generators/column_shared_blocks.h).
    bool columns_share_in_plane_line = false;
    // The largest |r_z| / max(|r_x|, |r_y|) over the rays: the z increment per
    // sampling plane where x or y drives.
    double largest_z_increment = 0.0;
};

SceneTraits analyse_scene(const Scene &scene);

// The largest z increment per sampling plane that the built-in column-shared
// form accepts (its block of sampling planes, column_shared_blocks.h).
double column_shared_z_increment_limit();

// Ray-samples one forward projection of the scene takes (rays times sampling
// planes inside the volume, the source-to-pixel segment in cone beam),
// computed on the host in double: the work figure of the benchmarks.
double count_ray_samples(const Scene &scene);

}  // namespace gjp
