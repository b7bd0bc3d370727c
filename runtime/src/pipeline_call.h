#pragma once
// What forward projection and backprojection share: the geometry input and
// calling a registered variant with its arguments matched by name.
#include <HalideBuffer.h>

#include <map>
#include <string>

#include "gjp/registry.h"
#include "gjp/scene.h"

namespace gjp::detail {

// The scene's ray families (ray_family.h), prepared in double, as the
// pipelines' geometry(k, angle) input.
Halide::Runtime::Buffer<float> geometry_buffer(const Scene &scene);

// The checks of check_variant_fits, for either direction: beam kind, 32-bit
// indexing limits of the buffers, the form's scene traits, OpenCL present.
void check_pipeline_fits(const Variant &variant, const Scene &scene);

// Calls the variant through its argv entry point, each argument found by its
// metadata name in `arguments` (buffers: halide_buffer_t *, scalars: a
// pointer to the value). Throws Error on an unknown argument or a failure.
void call_variant(const Variant &variant, const std::map<std::string, void *> &arguments);

}  // namespace gjp::detail
