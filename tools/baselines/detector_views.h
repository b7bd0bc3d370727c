#pragma once
// What both baselines prepare per view before their loops: the view's
// source (cone) or ray direction (parallel), its pixel (0, 0) and its u, v
// steps, in the volume's grid units (docs/conventions.md: voxel centres at
// integers, 0 .. N - 1), in double.
#include <array>
#include <cstdint>
#include <vector>

#include "gjp/scene.h"

namespace gjp {

struct DetectorView {
    std::array<double, 3> first;  // cone: the source; parallel: the ray direction
    std::array<double, 3> p00;    // the centre of pixel (row 0, column 0)
    std::array<double, 3> u, v;   // one column, one row
};

inline std::vector<DetectorView> detector_views(const Scene &scene, const std::array<int64_t, 3> &n) {
    const VolumeGrid &g = scene.volume;
    const bool cone = scene.beam == BeamKind::cone;
    const double half_c = 0.5 * double(scene.detector.cols - 1), half_r = 0.5 * double(scene.detector.rows - 1);
    std::vector<DetectorView> views(scene.views.size());
    for (size_t k = 0; k < views.size(); k++) {
        const GeometryRow &row = scene.views[k];
        DetectorView &w = views[k];
        for (int d = 0; d < 3; d++) {
            w.u[d] = row[6 + d] / g.spacing[d];
            w.v[d] = row[9 + d] / g.spacing[d];
            const double centre = (row[3 + d] - g.offset[d]) / g.spacing[d] + 0.5 * double(n[d] - 1);
            w.p00[d] = centre - half_c * w.u[d] - half_r * w.v[d];
            w.first[d] = cone ? (row[d] - g.offset[d]) / g.spacing[d] + 0.5 * double(n[d] - 1) : row[d] / g.spacing[d];
        }
    }
    return views;
}

}  // namespace gjp
