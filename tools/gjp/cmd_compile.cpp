// gjp compile: a scene's own projector, AOT-compiled: only the code the scene
// needs (its beam kind, the driving axes its rays use, the column-shared form
// where its rows allow it, large-buffer indexing only past 2^31 bytes, OpenCL
// only when asked for, its tuned schedule when schedules/tuned.json has one).
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

#include <nlohmann/json.hpp>

#include "cli.h"
#include "gjp/forward.h"
#include "gjp/scene_analysis.h"
#include "gjp/scene_file.h"
#include "scene_compiler.h"

namespace gjp::cli {

namespace {

struct CompileOptions {
    std::string scene, out, name, target, targets, tuning;
};

// --targets: the scene's own words (host, host-opencl) or the build's named
// instruction sets (sse41, avx2, avx512, opencl: a library that runs on every
// CPU with them, whichever machine compiles it), as Halide targets.
std::string named_target(const std::string &name) {
    if (name == "host" || name == "host-opencl") return name;
    try {
        return halide_target_of_isa(name);
    } catch (const Error &) {
        throw Error("--targets: '" + name + "' is none of host, host-opencl, sse41, avx2, avx512, opencl");
    }
}

// The directory of one target's library when there are several: its name.
std::string target_folder(const std::string &name, Direction direction) {
    return direction == Direction::forward ? name : name + "-backward";
}

void run_compile(const CompileOptions &o) {
    const SceneFile sf = read_scene_file(o.scene);
    if (!o.target.empty() && !o.targets.empty()) throw Error("--target and --targets: give one of them");
    std::vector<std::string> targets = sf.targets;
    if (!o.target.empty()) {
        if (std::find(targets.begin(), targets.end(), o.target) == targets.end())
            throw Error("--target " + o.target + " is not among the scene's targets");
        targets = {o.target};
    }
    if (!o.targets.empty()) targets = comma_list(o.targets);
    if (targets.empty()) throw Error("--targets: no target named");
    const std::string tuning = o.tuning.empty() ? default_tuning_file() : o.tuning;
    const bool several = targets.size() * sf.directions.size() > 1;
    for (const Direction direction : sf.directions)
        for (const std::string &name : targets) {
            const std::string target = named_target(name);
            // One directory per (direction, target) when the scene asks for several.
            std::filesystem::path dir = o.out;
            if (several) dir /= target_folder(name, direction);
            const VariantRequest request = direction == Direction::forward
                                               ? scene_variant_request(sf, target, tuning, o.name)
                                               : scene_backprojector_request(sf, target, o.name);
            std::fprintf(stderr, "gjp compile: %s for %s (%s) ...\n", request.function_name.c_str(), target.c_str(),
                         request.describe.value("summary", std::string()).c_str());
            const auto t0 = std::chrono::steady_clock::now();
            const CompiledVariant v = compile_variant(request, dir.string());
            std::fprintf(stderr, "gjp compile: %s, %s, %s, %s in %.1f s\n", v.static_library.c_str(),
                         v.shared_library.c_str(), v.header.c_str(), v.manifest.c_str(), seconds_since(t0));
        }
}

}  // namespace

void register_compile(CLI::App &app) {
    auto o = std::make_shared<CompileOptions>();
    auto *cmd =
        app.add_subcommand("compile", "compile a scene's own projector (static + shared library, header, manifest)");
    cmd->add_option("scene", o->scene, "scene file (JSON, docs/scene-format.md)")->required();
    cmd->add_option("-o,--out", o->out, "output directory (one per target when the scene lists several)")->required();
    cmd->add_option("--name", o->name, "C name of the pipeline (default gjp_<scene>_<backend>)");
    cmd->add_option("--target", o->target, "compile only this one of the scene's targets");
    cmd->add_option("--targets", o->targets,
                    "compile for these targets instead of the scene's: host, host-opencl, sse41, avx2, avx512, opencl "
                    "(comma-separated; one library each)");
    cmd->add_option("--tuning", o->tuning, "tuned schedules (default: schedules/tuned.json)");
    cmd->callback([o] { run_compile(*o); });
}

}  // namespace gjp::cli
