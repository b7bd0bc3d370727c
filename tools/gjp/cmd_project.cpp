// gjp project: forward-project a volume file through one variant.
#include <cstdio>
#include <memory>

#include "cli.h"
#include "gjp/cross_validation.h"
#include "gjp/forward.h"
#include "gjp/image_io.h"
#include "gjp/library_loader.h"
#include "gjp/phantom.h"
#include "gjp/plan.h"
#include "gjp/reconstruction.h"
#include "gjp/registry.h"
#include "gjp/scene_file.h"

namespace gjp::cli {

namespace {

struct ProjectOptions {
    SceneOptions scene;
    std::string scene_file, volume, backend = "auto", out, library;
    Model projector = Model::gjp_lin;
    bool no_check = false;
};

// The generic form of every built-in variant agrees with a specialised one to
// float32 reassociation (measured ~5e-7 relative; gjp demo uses the same bound).
constexpr double kLibraryTolerance = 1e-5;

void run_project(const ProjectOptions &o) {
    PhaseClock phases;
    const Scene scene = o.scene_file.empty() ? o.scene.build() : read_scene_file(o.scene_file).scene;
    phases.mark("scene");
    const Variant &variant =
        o.library.empty() ? find_variant({o.projector, scene, choose_backend(o.backend)}) : load_library(o.library);
    if (!o.library.empty())
        std::fprintf(stderr, "loaded %s from %s: %s, %s form, target %s\n", variant.name.c_str(), o.library.c_str(),
                     to_string(variant.model).c_str(), to_string(variant.form).c_str(), variant.target.c_str());
    // The plan checks the variant against the scene once, before the volume
    // is read, and prepares the geometry of every view.
    std::unique_ptr<ForwardPlan> plan;
    try {
        plan = std::make_unique<ForwardPlan>(variant, scene);
    } catch (const Error &e) {
        if (o.library.empty()) throw;
        throw Error("the library in " + o.library + " does not fit this scene: " + e.what());
    }
    phases.mark("variant chosen, checked, geometry prepared");
    const Volume volume = read_volume(o.volume, scene.volume.shape);
    phases.mark("volume read");
    const auto t0 = std::chrono::steady_clock::now();
    const std::vector<float> native = plan->layout().from_volume(volume);
    phases.mark("volume in the pipeline layout");
    Projections p(scene.n_angles(), scene.detector.rows, scene.detector.cols);
    plan->forward(native.data(), all_views(scene.n_angles()), p.data.data());
    const double s = seconds_since(t0);
    phases.mark("pipeline");
    write_projections(o.out, p);
    phases.mark("projections written");
    std::fprintf(stderr, "%s: %lld projections of %lldx%lld in %.3f s (%.2f ms per projection) -> %s\n",
                 variant.name.c_str(), (long long)p.n_angles, (long long)p.rows, (long long)p.cols, s,
                 1e3 * s / double(p.n_angles), o.out.c_str());
    if (o.library.empty() || o.no_check) return;
    // A loaded library is checked against the generic built-in variant of its model.
    const Variant &generic = find_variant({variant.model, scene.beam});
    const Agreement a = compare(forward(volume, scene, generic), p, kLibraryTolerance);
    phases.mark("checked against the built-in");
    std::printf("%s vs built-in %s: %s\n", variant.name.c_str(), generic.name.c_str(), a.summary().c_str());
    if (!a.pass) exit_status = 2;
}

}  // namespace

void register_project(CLI::App &app) {
    auto o = std::make_shared<ProjectOptions>();
    auto *cmd = app.add_subcommand("project", "forward-project a volume");
    o->scene.add_to(cmd);
    cmd->add_option("--volume", o->volume, "volume file (.raw, .tif, .exr)")->required();
    add_kind_option(cmd, "--projector", o->projector, "gjp-lin, gjp-spl, pencil or pencil-2x2");
    cmd->add_option("--backend", o->backend, "cpu, opencl, or auto (OpenCL on a GPU, else CPU)");
    cmd->add_option("--out", o->out, "projection file (.raw, .tif, .exr)")->required();
    cmd->add_option("--scene-file", o->scene_file,
                    "scene file (JSON, docs/scene-format.md) instead of --scene/--geometry");
    cmd->add_option("--library", o->library, "run the library compiled by gjp compile in this directory");
    cmd->add_flag("--no-check", o->no_check, "with --library: skip the check against the built-in generic variant");
    cmd->callback([o] { run_project(*o); });
}

}  // namespace gjp::cli
