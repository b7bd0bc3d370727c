#pragma once
// Compiles one variant of a gjp generator ahead of time, outside CMake: runs
// the generator executable, links a shared library beside the static one, and
// writes a manifest that the runtime's loader (gjp/library_loader.h) reads.
// Used by `gjp compile` (a scene's own projector) and `gjp tune` (schedules).
#include <map>
#include <string>

#include <nlohmann/json.hpp>

namespace gjp {

struct VariantRequest {
    std::string generator = "gjp_forward";      // generator name in the generator executable
    std::string function_name;                  // C symbol of the pipeline
    std::string target = "host";                // Halide target string
    std::map<std::string, std::string> params;  // GeneratorParams: kernel=lin beam=cone column_shared=true ...
    // "", "Mullapudi2016", "Adams2019" or "Li2018": then auto_schedule=true and
    // the plugin from /usr/lib/x86_64-linux-gnu/halide14/.
    std::string autoscheduler;
    nlohmann::json describe;  // model, beam, form, scene traits...: copied into the manifest
};

struct CompiledVariant {
    std::string dir, static_library, shared_library, header, manifest;  // absolute paths
};

// The generator executable: $GJP_GENERATOR, else the one installed beside the
// running program, else the one of the build tree this was configured in.
std::string generator_executable();

// Runs the generator, links DIR/lib<fn>.so (c++ -shared, or $CXX), writes
// DIR/manifest.json. Throws Error with the generator's or linker's output
// when a step fails; DIR then holds no manifest.
CompiledVariant compile_variant(const VariantRequest &request, const std::string &out_dir);

}  // namespace gjp
