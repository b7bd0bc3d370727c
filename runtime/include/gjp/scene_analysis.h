#pragma once
// What a scene's own rays need of a pipeline: which driving axes occur, and
// whether the rows of each detector column share their in-plane line (the
// condition of the column-shared form, generators/gjp_column_shared.h).
// Decided from the prepared float geometry, exactly as the pipelines see it:
// in the pipelines' axes (scene.h: pipeline_axes), where z is the axis the
// detector rows step along.
#include <array>

#include "scene.h"

namespace gjp {

struct SceneTraits {
    AxisOrder axes;                                   // the pipelines' axes the traits are given in
    std::array<bool, 3> drives{false, false, false};  // pipeline axis k drives some ray
    // Every column's rays share the in-plane line (v parallel to z and the
    // anchor plane's normal in the x-y plane) and z never drives: the
    // column-shared form's condition, with its blocks' bound on the z
    // increment below (common/gjp/column_shared_blocks.h).
    bool columns_share_in_plane_line = false;
    // The largest |r_z| / max(|r_x|, |r_y|) over the rays: the z increment per
    // sampling plane where x or y drives.
    double largest_z_increment = 0.0;
    // Where columns share their in-plane line: the fewest columns apart
    // (over all views) beyond which two columns' in-plane lines stay more
    // than 2 voxels apart everywhere in the volume, so that they never touch
    // the same voxel line (column_shared_blocks.h: the column-shared
    // transpose's parallel blocks need it <= block + 1). 0: not computed or
    // never (a source inside the volume).
    int64_t column_gap = 0;
    // Every voxel line along z projects into one detector column in every
    // view: the z terms of col * w and of w in the voxel-driven table
    // (voxel_driven.h) are zero, bit for bit. The voxel-driven column-shared
    // form's condition (generators/voxel_driven.h).
    bool voxel_lines_share_column = false;
};

// The axes the runtime gives the scene's pipelines (scene.h: AxisOrder): z is
// the world axis the detector rows step along most (summed over the views),
// x and y the other two in world order, wherever that axis never comes near
// driving a ray (so the tie rule of the driving axis, lowest world axis
// first, still holds); else the world's axes. A scan about x or y then runs
// exactly like one about z, in the column-shared form where it applies.
AxisOrder pipeline_axes(const Scene &scene);

// In the axes the runtime gives the scene's pipelines (pipeline_axes), or in `axes`.
SceneTraits analyse_scene(const Scene &scene);
SceneTraits analyse_scene(const Scene &scene, const AxisOrder &axes);

// The largest z increment per sampling plane that the column-shared form
// with this block of sampling planes accepts (column_shared_blocks.h; 0: no
// block, any increment under 1).
double column_shared_z_increment_limit(int plane_block);
// The column-shared transpose runs the scene: its columns share their
// in-plane line, and its parallel blocks of columns touch disjoint voxel
// lines (column_gap, column_shared_blocks.h).
bool column_shared_transpose_runs(const SceneTraits &traits);
// The largest block (2 .. 8) that the scene's z increment admits; 0 if none.
int largest_plane_block(const SceneTraits &traits);

// Ray-samples one forward projection of the scene takes (rays times sampling
// planes inside the volume, the source-to-pixel segment in cone beam),
// computed on the host in double: the work figure of the benchmarks.
double count_ray_samples(const Scene &scene);

}  // namespace gjp
