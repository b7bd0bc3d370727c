// gjp project: forward-project a volume file through one variant.
#include <algorithm>
#include <cstdio>
#include <memory>

#include "cli.h"
#include "gjp/cross_validation.h"
#include "gjp/forward.h"
#include "gjp/image_io.h"
#include "gjp/library_loader.h"
#include "gjp/mapped_file.h"
#include "gjp/phantom.h"
#include "gjp/plan.h"
#include "gjp/reconstruction.h"
#include "gjp/registry.h"
#include "gjp/scene_file.h"
#include "gjp/slabs.h"
#include "memory_limit.h"
#include "ranks.h"

namespace gjp::cli {

namespace {

struct ProjectOptions {
    SceneOptions scene;
    std::string scene_file, volume, backend = "auto", out, library;
    Model projector = Model::gjp_lin;
    MemoryLimitOption memory;
    int views = 0;  // an evenly spaced subset; 0: all
    bool no_check = false;
};

// The generic form of every built-in variant agrees with a specialised one to
// float32 reassociation (measured ~5e-7 relative; gjp demo uses the same bound).
constexpr double kLibraryTolerance = 1e-5;
// Views a check of a library on a slabbed volume runs (evenly spaced): each
// is a full projection, the whole stack would double the run.
constexpr int kSlabbedCheckViews = 4;

// The volume of a slabbed run, read as the slabs need it: a .raw file mapped,
// a .tif or .exr file read whole where that fits beside the projections, and
// page by page (a slab's planes at a time) where it does not.
struct SlabbedVolume {
    std::unique_ptr<MappedRawVolume> mapped;
    std::unique_ptr<VolumePages> pages;
    Volume read;
    const float *data = nullptr;  // mapped or read whole
    double resident_bytes = 0;    // what it holds in memory for the whole run
};

SlabbedVolume open_slabbed_volume(const std::string &path, const Scene &scene, double room) {
    SlabbedVolume v;
    if (is_raw_path(path)) {
        v.mapped = std::make_unique<MappedRawVolume>(path, scene.volume.shape);
        v.data = v.mapped->data();
        return v;
    }
    const double whole = 4.0 * double(scene.volume.voxels());
    if (whole > room / 2) {
        v.pages = std::make_unique<VolumePages>(path, scene.volume.shape);
        return v;
    }
    v.resident_bytes = whole;
    v.read = read_volume(path, scene.volume.shape);
    v.data = v.read.data.data();
    return v;
}

// The projections of all views of a volume too large for one call, or for
// the memory limit, in z-slabs.
Projections project_in_slabs(const ProjectOptions &o, const Variant &variant, const Scene &scene) {
    const double limit = o.memory.bytes();
    Projections p(scene.n_angles(), scene.detector.rows, scene.detector.cols);
    const double stack = 4.0 * double(p.data.size());
    if (stack >= limit)
        throw Error("the projection stack (" + byte_text(stack) + ") alone does not fit in the memory limit of " +
                    byte_text(limit) + "; raise --memory-limit or project fewer views per run");
    const SlabbedVolume volume = open_slabbed_volume(o.volume, scene, limit - stack);
    std::fprintf(stderr, "%s: the volume (%s) in z-slabs within %s%s\n", variant.name.c_str(),
                 byte_text(4.0 * double(scene.volume.voxels())).c_str(), byte_text(limit).c_str(),
                 volume.pages ? ", read page by page" : "");
    // Read by pages, each slab's planes are held twice (as read, and in the
    // pipeline layout): half the room each.
    const double room = limit - stack - volume.resident_bytes;
    const SlabSettings settings = slab_settings(volume.pages ? room / 2 : room, "project", [&](const ZSlab &slab) {
        if (volume.mapped) volume.mapped->release_planes(slab.z0, slab.nz);
    });
    if (!volume.pages) {
        forward_in_slabs(variant, scene, volume.data, all_views(scene.n_angles()), p.data.data(), settings);
        return p;
    }
    std::vector<float> planes;
    const size_t plane = size_t(scene.volume.shape[0] * scene.volume.shape[1]);
    forward_in_slabs(
        variant, scene,
        [&](const ZSlab &slab) {
            planes.resize(size_t(slab.nz) * plane);
            volume.pages->read(slab.z0, slab.nz, planes.data());
            return static_cast<const float *>(planes.data());
        },
        all_views(scene.n_angles()), p.data.data(), settings);
    return p;
}

// A loaded library against the generic built-in variant of its model: on all
// views where the volume fits one call, else on a few views in slabs. A check
// that cannot run is reported; it does not undo a good result.
void check_library(const ProjectOptions &o, const Variant &library, const Scene &scene, const Volume &volume,
                   const Projections &p) {
    try {
        const Variant &generic = find_variant({library.model, scene.beam});
        Agreement a;
        if (fits_one_call(scene, generic) && one_call_bytes(scene) < o.memory.bytes()) {
            a = compare(forward(volume, scene, generic), p, kLibraryTolerance);
        } else {
            const std::vector<int64_t> views = evenly_spaced_views(scene.n_angles(), kSlabbedCheckViews);
            Projections mine(int64_t(views.size()), p.rows, p.cols), theirs = mine;
            const size_t image = size_t(p.rows * p.cols);
            for (size_t i = 0; i < views.size(); i++)
                std::copy_n(&p.data[size_t(views[i]) * image], image, &mine.data[i * image]);
            forward_in_slabs(generic, scene, volume.data.data(), views, theirs.data.data(),
                             slab_settings(o.memory.bytes() - 4.0 * double(volume.data.size()), "check"));
            a = compare(theirs, mine, kLibraryTolerance);
            std::printf("(checked on %zu of the %lld views, in z-slabs)\n", views.size(), (long long)p.n_angles);
        }
        std::printf("%s vs built-in %s: %s\n", library.name.c_str(), generic.name.c_str(), a.summary().c_str());
        if (!a.pass) exit_status = 2;
    } catch (const Error &e) {
        std::printf("%s: the check against the built-in variant could not run: %s\n", library.name.c_str(), e.what());
    }
}

// The scene with this rank's part of the views (all of them on one rank).
Scene views_of_this_rank(const Scene &all) {
    if (Ranks::size() == 1) return all;
    const auto [begin, end] = part_of(all.n_angles(), Ranks::rank(), Ranks::size());
    Scene s = all;
    s.views.assign(all.views.begin() + begin, all.views.begin() + end);
    return s;
}

// Every rank's projections, in view order, on rank 0 (empty elsewhere).
Projections gather_views(const Scene &all, const Projections &mine) {
    Projections whole(0, mine.rows, mine.cols);
    if (Ranks::is_root()) whole = Projections(all.n_angles(), mine.rows, mine.cols);
    std::vector<size_t> offset, count;
    Ranks::parts(all.n_angles(), size_t(mine.rows * mine.cols), offset, count);
    Ranks::gather_to_root(mine.data.data(), whole.data.data(), offset, count);
    return whole;
}

void run_project(const ProjectOptions &o) {
    PhaseClock phases;
    const Scene all =
        view_subset(o.scene_file.empty() ? o.scene.build() : read_scene_file(o.scene_file).scene, o.views);
    if (Ranks::size() > 1 && !o.library.empty()) throw Error("--library runs as one process, not under mpirun");
    // Under mpirun each rank projects its part of the views; all of them
    // take the variant the whole scene picks, so the parts are what one
    // process computes.
    const Scene scene = views_of_this_rank(all);
    phases.mark("scene");
    const Variant &variant =
        o.library.empty() ? find_variant({o.projector, all, choose_backend(o.backend)}) : load_library(o.library);
    if (!o.library.empty())
        std::fprintf(stderr, "loaded %s from %s: %s, %s form, target %s\n", variant.name.c_str(), o.library.c_str(),
                     to_string(variant.model).c_str(), to_string(variant.form).c_str(), variant.target.c_str());
    // A built-in variant takes any volume, in slabs where one call cannot;
    // a library runs the scene it was compiled for in one call.
    const bool slabbed =
        o.library.empty() && (!fits_one_call(scene, variant) || one_call_bytes(scene) > o.memory.bytes());
    // The time reported: from the volume in memory (a slabbed run reads it
    // as it goes) to the projections.
    auto t0 = std::chrono::steady_clock::now();
    Projections p(0, all.detector.rows, all.detector.cols);
    Volume volume;  // where it is read whole
    if (scene.views.empty()) {
        // (more ranks than views: nothing to do here)
    } else if (slabbed) {
        p = project_in_slabs(o, variant, scene);
        phases.mark("pipeline, in z-slabs");
    } else {
        // The plan checks the variant against the scene once, before the
        // volume is read, and prepares the geometry of every view.
        std::unique_ptr<ForwardPlan> plan;
        try {
            plan = std::make_unique<ForwardPlan>(variant, scene);
        } catch (const Error &e) {
            if (o.library.empty()) throw;
            throw Error("the library in " + o.library + " does not fit this scene: " + e.what());
        }
        phases.mark("variant chosen, checked, geometry prepared");
        volume = read_volume(o.volume, scene.volume.shape);
        phases.mark("volume read");
        t0 = std::chrono::steady_clock::now();
        const std::vector<float> native = plan->layout().from_volume(volume);
        phases.mark("volume in the pipeline layout");
        p = Projections(scene.n_angles(), scene.detector.rows, scene.detector.cols);
        plan->forward(native.data(), all_views(scene.n_angles()), p.data.data());
        phases.mark("pipeline");
    }
    if (Ranks::size() > 1) {
        p = gather_views(all, p);
        if (!Ranks::is_root()) return;
    }
    const double s = seconds_since(t0);
    write_projections(o.out, p);
    phases.mark("projections written");
    std::fprintf(stderr, "%s: %lld projections of %lldx%lld in %.3f s (%.2f ms per projection%s) -> %s\n",
                 variant.name.c_str(), (long long)p.n_angles, (long long)p.rows, (long long)p.cols, s,
                 1e3 * s / double(p.n_angles), ranks_text().c_str(), o.out.c_str());
    if (o.library.empty() || o.no_check) return;
    check_library(o, variant, scene, volume, p);
    phases.mark("checked against the built-in");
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
    o->memory.add_to(cmd);
    cmd->add_option("--views", o->views, "N: an evenly spaced subset of N of the scene's views (default: all)");
    cmd->callback([o] { run_project(*o); });
}

}  // namespace gjp::cli
