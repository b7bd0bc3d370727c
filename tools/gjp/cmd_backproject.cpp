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
#include "gjp/plan.h"
#include "gjp/registry.h"
#include "gjp/scene_file.h"
#include "gjp/slabs.h"
#include "gjp/volume_output.h"
#include "memory_limit.h"
#include "ranks.h"

namespace gjp::cli {

namespace {

struct BackprojectOptions {
    SceneOptions scene;
    std::string scene_file, projections, backend = "auto", out, library;
    Model projector = Model::gjp_lin;
    int runs = 1;
    MemoryLimitOption memory;
    int views = 0;  // an evenly spaced subset; 0: all
    bool no_check = false;
};

// A compiled backprojector against the built-in one: the same operator, so
// float32 reassociation only (as for forward libraries).
constexpr double kLibraryTolerance = 1e-5;

// The backprojection of a volume too large for one call, or for the memory
// limit, in z-slabs, written slab by slab through a memory map (of a .raw
// output, or of a .tif or .exr output's scratch .raw: SlabbedVolumeOutput),
// the whole volume never in memory.
void backproject_in_slabs(const BackprojectOptions &o, const Variant &variant, const Scene &scene) {
    if (o.runs > 1) throw Error("--runs times one call over the whole volume; this one runs in z-slabs");
    const double limit = o.memory.bytes();
    const double stack = projection_stack_bytes(scene);
    const double volume_bytes = 4.0 * double(scene.volume.voxels());
    const double room = mapped_slab_room(limit - stack);
    if (room <= 0)
        throw Error("the projections (" + byte_text(stack) + ") do not fit in the memory limit of " + byte_text(limit));
    const auto t0 = std::chrono::steady_clock::now();
    const Projections p = read_projections(o.projections, {scene.n_angles(), scene.detector.rows, scene.detector.cols});
    std::fprintf(stderr, "%s: the volume (%s) in z-slabs within %s\n", variant.name.c_str(),
                 byte_text(volume_bytes).c_str(), byte_text(limit).c_str());
    const size_t plane = size_t(scene.volume.shape[0] * scene.volume.shape[1]);
    plan_z_slabs(scene, variant, slab_settings(room, "backproject"));  // its errors before any file is made
    SlabbedVolumeOutput out(o.out, scene.volume.shape);
    backward_in_slabs(variant, scene, p.data.data(), all_views(scene.n_angles()), out.data(),
                      slab_settings(room, "backproject", [&](const ZSlab &slab) {
                          out.flush(size_t(slab.z0) * plane, size_t(slab.nz) * plane);
                      }));
    out.commit();
    std::fprintf(stderr, "%s: %lld projections of %lldx%lld onto %s voxels in z-slabs in %.3f s -> %s\n",
                 variant.name.c_str(), (long long)p.n_angles, (long long)p.rows, (long long)p.cols,
                 shape_text(scene.volume.shape).c_str(), seconds_since(t0), o.out.c_str());
}

// Under mpirun: each rank backprojects every view into its part of the z
// planes (a slab of its own, gjp/slabs.h, within its --memory-limit), and
// rank 0 writes the parts into the output as they come.
void backproject_on_ranks(const BackprojectOptions &o, const Variant &variant, const Scene &scene) {
    if (o.runs > 1 || !o.library.empty()) throw Error("--runs and --library run as one process, not under mpirun");
    const auto t0 = std::chrono::steady_clock::now();
    const Projections p = read_projections(o.projections, {scene.n_angles(), scene.detector.rows, scene.detector.cols});
    const double limit = o.memory.bytes(), stack = 4.0 * double(p.data.size());
    if (stack >= limit)
        throw Error("the projections (" + byte_text(stack) + ") do not fit in the memory limit of " + byte_text(limit));
    const auto [z0, z1] = part_of(scene.volume.shape[2], Ranks::rank(), Ranks::size());
    std::vector<float> mine;
    if (z1 > z0) {
        const Scene slab = slab_scene(scene, {z0, z1 - z0});
        mine.resize(size_t(slab.volume.voxels()));
        backward_in_slabs(variant, slab, p.data.data(), all_views(scene.n_angles()), mine.data(),
                          slab_settings(limit - stack - 4.0 * double(mine.size()), "backproject"));
    }
    std::vector<size_t> offset, count;
    Ranks::parts(scene.volume.shape[2], size_t(scene.volume.shape[0] * scene.volume.shape[1]), offset, count);
    if (!Ranks::is_root()) return Ranks::gather_to_root(mine.data(), nullptr, offset, count);
    SlabbedVolumeOutput out(o.out, scene.volume.shape);
    Ranks::gather_to_root(mine.data(), out.data(), offset, count);
    out.commit();
    std::fprintf(stderr, "%s: %lld projections of %lldx%lld onto %s voxels in %.3f s (%d ranks, a z-slab each) -> %s\n",
                 variant.name.c_str(), (long long)p.n_angles, (long long)p.rows, (long long)p.cols,
                 shape_text(scene.volume.shape).c_str(), seconds_since(t0), Ranks::size(), o.out.c_str());
}

void run_backproject(const BackprojectOptions &o) {
    if (o.runs < 1) throw Error("--runs must be at least 1, got " + std::to_string(o.runs));
    const Scene scene =
        view_subset(o.scene_file.empty() ? o.scene.build() : read_scene_file(o.scene_file).scene, o.views);
    const Variant &variant = o.library.empty()
                                 ? find_variant({o.projector, scene, choose_backend(o.backend), Direction::backward})
                                 : load_library(o.library);
    if (!o.library.empty())
        std::fprintf(stderr, "loaded %s from %s: %s %s, target %s\n", variant.name.c_str(), o.library.c_str(),
                     to_string(variant.model).c_str(), to_string(variant.direction).c_str(), variant.target.c_str());
    if (Ranks::size() > 1) return backproject_on_ranks(o, variant, scene);
    // A built-in variant takes any volume, in slabs where one call cannot;
    // a library runs the scene it was compiled for in one call.
    if (o.library.empty() && (!fits_one_call(scene, variant) || one_call_bytes(scene) > o.memory.bytes()))
        return backproject_in_slabs(o, variant, scene);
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
    o->memory.add_to(cmd);
    cmd->add_option("--views", o->views, "N: an evenly spaced subset of N of the scene's views (default: all)");
    cmd->callback([o] { run_backproject(*o); });
}

}  // namespace gjp::cli
