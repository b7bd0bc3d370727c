#pragma once
// The voxel-driven backprojector: each voxel centre projected onto each
// detector, bilinear interpolation there (zero outside the detector), times
// the cone-beam distance weight (SOD / U)^2, summed over the projections.
// U is the voxel's depth from the source along the central ray (source to
// detector centre) and SOD the volume centre's; parallel beams weigh 1.
// A fast gather, not the transpose of a forward projector: FDK uses it.
#include <memory>
#include <string>
#include <vector>

#include "arrays.h"
#include "gjp/voxel_geometry.h"
#include "registry.h"
#include "scene.h"

namespace gjp {

// The pipeline's geometry table, computed in double and rounded once: per
// projection 16 numbers, four rows (col * w, row * w, w, U / SOD) of an
// affine map of voxel-grid coordinates (x, y, z, 1).
std::vector<float> voxel_driven_geometry(const Scene &scene);
constexpr int voxel_driven_geometry_row_size = voxel_geometry::size;

// The compiled variants: find_variant({Model::voxel_driven, beam, backend,
// Direction::backward}) (registry.h).

// Holds the pipeline's buffers, so that repeated runs (benchmarks,
// iterations) pay for the conversion and upload once.
class VoxelDrivenBackprojector {
public:
    // Validates the scene, the projections' shape and the variant.
    VoxelDrivenBackprojector(const Variant &variant, const Scene &scene, const Projections &projections);
    ~VoxelDrivenBackprojector();
    VoxelDrivenBackprojector(const VoxelDrivenBackprojector &) = delete;
    VoxelDrivenBackprojector &operator=(const VoxelDrivenBackprojector &) = delete;

    void run();             // runs the pipeline and waits for the device
    Volume result() const;  // the volume in the file layout (x fastest)

private:
    struct State;
    std::unique_ptr<State> state_;
};

Volume voxel_driven_backward(const Projections &projections, const Scene &scene, Backend backend = Backend::cpu);

}  // namespace gjp
