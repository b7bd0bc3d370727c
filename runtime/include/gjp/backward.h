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

// The matched transpose of find_variant(model, beam, backend): the same rays,
// sampling planes, neighbours and weights, so that <A x, y> = <x, A^T y>.
// Throws Error listing the compiled backprojectors when none matches.
const Variant &find_backprojector(const std::string &model, BeamKind beam, const std::string &backend);
// The fastest backprojector of the model that can run this scene: the
// transpose of a specialised form where the scene's rays allow it (the
// column-shared form, scene_analysis.h), else the generic one. Same operator.
const Variant &pick_backprojector(const std::string &model, const Scene &scene, const std::string &backend);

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
