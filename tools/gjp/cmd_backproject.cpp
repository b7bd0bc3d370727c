// gjp backproject: the matched transpose of a forward projector applied to a
// projection file; --runs N times it (median per projection, GUPS).
#include <algorithm>
#include <cstdio>
#include <memory>
#include <vector>

#include "cli.h"
#include "gjp/backward.h"
#include "gjp/cross_validation.h"
#include "gjp/image_io.h"
#include "gjp/library_loader.h"
#include "gjp/registry.h"
#include "gjp/scene_file.h"

namespace gjp::cli {

namespace {

struct BackprojectOptions {
    SceneOptions scene;
    std::string scene_file, projections, backend = "auto", out, library;
    Model projector = Model::gjp_lin;
    int runs = 1;
    bool no_check = false;
};

// A compiled backprojector against the built-in one: the same operator, so
// float32 reassociation only (as for forward libraries).
constexpr double kLibraryTolerance = 1e-5;

void run_backproject(const BackprojectOptions &o) {
    if (o.runs < 1) throw Error("--runs must be at least 1, got " + std::to_string(o.runs));
    const Scene scene = o.scene_file.empty() ? o.scene.build() : read_scene_file(o.scene_file).scene;
    const Variant &variant = o.library.empty()
                                 ? find_variant({o.projector, scene, choose_backend(o.backend), Direction::backward})
                                 : load_library(o.library);
    if (!o.library.empty())
        std::fprintf(stderr, "loaded %s from %s: %s %s, target %s\n", variant.name.c_str(), o.library.c_str(),
                     to_string(variant.model).c_str(), to_string(variant.direction).c_str(), variant.target.c_str());
    try {
        check_backprojector_fits(variant, scene);  // before reading projections it cannot run
    } catch (const Error &e) {
        if (o.library.empty()) throw;
        throw Error("the library in " + o.library + " does not fit this scene: " + e.what());
    }
    const Projections p = read_projections(o.projections, {scene.n_angles(), scene.detector.rows, scene.detector.cols});
    BackProjector projector(variant, scene, p);
    const std::vector<double> seconds = time_runs([&] { projector.run(); }, o.runs, WarmUp::done_by_caller,
                                                  [&](int k, double s) {
                                                      if (o.runs > 1)
                                                          std::fprintf(stderr, "run %d of %d: %.3f s\n", k, o.runs, s);
                                                  });
    write_volume(o.out, projector.result());
    const double median = seconds[seconds.size() / 2];
    const double voxels = double(scene.volume.shape[0]) * double(scene.volume.shape[1]) * double(scene.volume.shape[2]);
    // GUPS: voxel updates per second, one update per voxel per projection.
    std::fprintf(stderr,
                 "%s: %lld projections of %lldx%lld onto %s voxels in %.3f s (median of %d: %.2f ms per projection, "
                 "%.3f GUPS) -> %s\n",
                 variant.name.c_str(), (long long)p.n_angles, (long long)p.rows, (long long)p.cols,
                 shape_text(scene.volume.shape).c_str(), median, o.runs, 1e3 * median / double(p.n_angles),
                 voxels * double(p.n_angles) / median / 1e9, o.out.c_str());
    if (o.library.empty() || o.no_check) return;
    // A loaded library is checked against the built-in transpose of its model.
    const Variant &builtin = find_variant({variant.model, scene.beam, Backend::cpu, Direction::backward});
    const Agreement a = compare(backward(p, scene, builtin), projector.result(), kLibraryTolerance);
    std::printf("%s vs built-in %s: %s\n", variant.name.c_str(), builtin.name.c_str(), a.summary().c_str());
    if (!a.pass) exit_status = 2;
}

}  // namespace

void register_backproject(CLI::App &app) {
    auto o = std::make_shared<BackprojectOptions>();
    auto *cmd = app.add_subcommand("backproject", "backproject projections with the matched transpose of a projector");
    o->scene.add_to(cmd);
    cmd->add_option("--projections", o->projections, "projection file (.raw, .tif, .exr)")->required();
    add_kind_option(cmd, "--projector", o->projector,
                    "the forward model whose transpose is applied: gjp-lin or gjp-spl");
    cmd->add_option("--backend", o->backend, "cpu, opencl, or auto (OpenCL on a GPU, else CPU)");
    cmd->add_option("--out", o->out, "volume file (.raw, .tif, .exr)")->required();
    cmd->add_option("--runs", o->runs, "run N times and report the median time and GUPS");
    cmd->add_option("--scene-file", o->scene_file,
                    "scene file (JSON, docs/scene-format.md) instead of --scene/--geometry");
    cmd->add_option("--library", o->library, "run a backprojector compiled by gjp compile (its directory) instead");
    cmd->add_flag("--no-check", o->no_check, "with --library: skip the check against the built-in backprojector");
    cmd->callback([o] { run_backproject(*o); });
}

}  // namespace gjp::cli
