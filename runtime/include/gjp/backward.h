#pragma once
// Backprojection through a registered backprojector: the matched transpose
// of a forward projector (A^T, where forward() is A), for iterative
// reconstruction.
#include <memory>
#include <string>
#include <vector>

#include "arrays.h"
#include "registry.h"
#include "scene.h"

namespace gjp {

// A backprojector of a GJP or pencil model (find_variant with
// Direction::backward) is the matched transpose of its forward projector: the
// same rays, sampling planes, neighbours and weights, so that
// <A x, y> = <x, A^T y>, in every form (the column-shared transpose included).

// Holds the pipeline's inputs and output in the pipeline layouts, so that
// repeated runs (benchmarks, iterations) pay for conversion and upload once.
class BackProjector {
public:
    // Validates the scene, the projections' shape and the variant's limits.
    // The pipeline sees the scene in the axes of pipeline_axes(scene), or of
    // `order` (a reconstruction keeps one order for all its view subsets).
    BackProjector(const Variant &variant, const Scene &scene, const Projections &projections);
    BackProjector(const Variant &variant, const Scene &scene, const Projections &projections, const AxisOrder &order);
    ~BackProjector();
    BackProjector(const BackProjector &) = delete;
    BackProjector &operator=(const BackProjector &) = delete;

    // Replaces the projections to backproject (same shape as the scene's).
    void set_projections(const Projections &projections);
    void run();             // runs the pipeline and waits for the device
    Volume result() const;  // copies the output back, file layout (x fastest)

private:
    struct State;
    std::unique_ptr<State> state_;
};

Volume backward(const Projections &projections, const Scene &scene, const Variant &variant);

// Throws Error when the backprojector cannot run the scene: not a
// backprojector, wrong beam kind, buffers past its indexing limits, OpenCL
// absent (the checks of check_variant_fits). Cheap: call it before reading
// or allocating projections.
void check_backprojector_fits(const Variant &variant, const Scene &scene);

}  // namespace gjp
