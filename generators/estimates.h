#pragma once
// The problem size every generator states for the autoschedulers (and for
// Halide's bounds reports): a scene S<n>, `angles` projections of n x n
// pixels. The built-in schedules do not read it; `gjp tune` sets it for the
// autoscheduled candidates (gjp_forward's estimate_size, estimate_angles).
#include "Halide.h"

namespace gjp {

struct SceneEstimate {
    int n = 256;
    int angles = 360;
};

// The volume with its one-voxel zero border (coordinates -1 .. n).
inline Halide::Region bordered_volume_estimate(const SceneEstimate &e) {
    return {{-1, e.n + 2}, {-1, e.n + 2}, {-1, e.n + 2}};
}
inline Halide::Region volume_estimate(const SceneEstimate &e) {
    return {{0, e.n}, {0, e.n}, {0, e.n}};
}
inline Halide::Region projection_estimate(const SceneEstimate &e) {
    return {{0, e.n}, {0, e.n}, {0, e.angles}};
}
// geometry(k, angle): `numbers` per projection.
inline Halide::Region geometry_estimate(const SceneEstimate &e, int numbers) {
    return {{0, numbers}, {0, e.angles}};
}

// Voxel sizes: 1 mm.
template <typename... Scalars>
void estimate_unit_voxels(Scalars &...voxel_sizes) {
    (voxel_sizes.set_estimate(1.0f), ...);
}

}  // namespace gjp
