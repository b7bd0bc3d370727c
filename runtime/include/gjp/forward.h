#pragma once
// Forward projection through a registered variant.
#include <memory>

#include "arrays.h"
#include "registry.h"
#include "scene.h"

namespace gjp {

// Holds the pipeline's inputs and output in the pipeline layouts, so that
// repeated runs (benchmarks) pay for conversion and upload only once.
class ForwardProjector {
public:
    // Validates the scene, the volume's shape and the variant's limits.
    // The pipeline sees the scene in the axes of pipeline_axes(scene), or of
    // `order` (a reconstruction keeps one order for all its view subsets).
    ForwardProjector(const Variant &variant, const Scene &scene, const Volume &volume);
    ForwardProjector(const Variant &variant, const Scene &scene, const Volume &volume, const AxisOrder &order);
    ~ForwardProjector();
    ForwardProjector(const ForwardProjector &) = delete;
    ForwardProjector &operator=(const ForwardProjector &) = delete;

    void run();                  // runs the pipeline and waits for the device
    Projections result() const;  // copies the output back, file layout

private:
    struct State;
    std::unique_ptr<State> state_;
};

Projections forward(const Volume &volume, const Scene &scene, const Variant &variant);

// The error handler installed in every Halide runtime this library calls (its
// own, and those of loaded libraries): Halide's default abort()s the process;
// this one keeps the message (per thread) for the Error that run() throws.
void record_halide_error(void *user_context, const char *message);

// Throws Error when the variant cannot run the scene: wrong beam kind, buffers
// past its indexing limits (no large_buffers), OpenCL absent. Cheap: call it
// before reading or allocating a volume.
void check_variant_fits(const Variant &variant, const Scene &scene);

// Whether the scene's padded volume or projection stack passes 2^31 bytes,
// the limit of a pipeline built without the large_buffers target feature.
bool needs_large_buffers(const Scene &scene);

}  // namespace gjp
