#include "pipeline_call.h"

#include <HalideRuntime.h>

#include <cstring>
#include <vector>

#include "gjp/error.h"
#include "gjp/forward.h"

namespace gjp {

namespace {
// Halide's default error handler aborts; ours keeps the message for the Error
// that call_variant throws (one per thread: pipelines may run concurrently).
thread_local std::string last_halide_error;
}  // namespace

void record_halide_error(void *, const char *message) {
    last_halide_error = message ? message : "";
}

}  // namespace gjp

namespace gjp::detail {

Halide::Runtime::Buffer<float> geometry_buffer(const Scene &scene) {
    const std::vector<float> g = pipeline_geometry(scene);
    Halide::Runtime::Buffer<float> b(pipeline_geometry_row_size(), int(scene.n_angles()));
    std::memcpy(b.data(), g.data(), g.size() * sizeof(float));
    b.set_host_dirty();
    return b;
}

void call_variant(const Variant &variant, const std::map<std::string, void *> &arguments) {
    const halide_filter_metadata_t *md = variant.metadata();
    std::vector<void *> args(size_t(md->num_arguments), nullptr);
    for (int i = 0; i < md->num_arguments; i++) {
        const auto it = arguments.find(md->arguments[i].name);
        if (it == arguments.end())
            throw Error("variant " + variant.name + " has an unknown argument '" + md->arguments[i].name + "'");
        args[size_t(i)] = it->second;
    }
    // The built-in variants' shared runtime reports to record_halide_error too
    // (loaded libraries install it in their own runtime: library_loader.cpp).
    static const bool handler_installed = (halide_set_error_handler(record_halide_error), true);
    (void)handler_installed;
    last_halide_error.clear();
    const int status = variant.argv(args.data());
    if (status != 0)
        throw Error("pipeline " + variant.name + " failed with Halide error " + std::to_string(status) +
                    (last_halide_error.empty() ? std::string() : ": " + last_halide_error));
}

}  // namespace gjp::detail
