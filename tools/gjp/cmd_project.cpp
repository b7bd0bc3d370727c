// gjp project: forward-project a volume file through one variant.
// gjp compare: the agreement of two projection files.
#include <cstdio>
#include <memory>

#include "cli.h"
#include "gjp/cross_validation.h"
#include "gjp/forward.h"
#include "gjp/image_io.h"
#include "gjp/registry.h"

namespace gjp::cli {

namespace {

struct ProjectOptions {
    SceneOptions scene;
    std::string volume, projector = "gjp-lin", backend = "auto", out;
};

void run_project(const ProjectOptions &o) {
    const Scene scene = o.scene.build();
    const Variant &variant = pick_variant(o.projector, scene, choose_backend(o.backend));
    check_variant_fits(variant, scene);  // before reading a volume it cannot run
    const Volume volume = read_volume(o.volume, scene.volume.shape);
    const auto t0 = std::chrono::steady_clock::now();
    const Projections p = forward(volume, scene, variant);
    const double s = seconds_since(t0);
    write_projections(o.out, p);
    std::fprintf(stderr, "%s: %lld projections of %lldx%lld in %.3f s (%.2f ms per projection) -> %s\n",
                 variant.name.c_str(), (long long)p.n_angles, (long long)p.rows, (long long)p.cols, s,
                 1e3 * s / double(p.n_angles), o.out.c_str());
}

struct CompareOptions {
    std::string reference, test, shape;
    double tolerance = 1e-5;
};

void run_compare(const CompareOptions &o) {
    std::array<int64_t, 3> shape{0, 0, 0};
    if (!o.shape.empty()) shape = parse_list<3, int64_t>(o.shape, "--shape");
    const Agreement a = compare(read_projections(o.reference, shape), read_projections(o.test, shape), o.tolerance);
    std::printf("%s vs %s: %s\n", o.test.c_str(), o.reference.c_str(), a.summary().c_str());
    if (!a.pass) exit_status = 2;
}

}  // namespace

void register_project(CLI::App &app) {
    auto o = std::make_shared<ProjectOptions>();
    auto *cmd = app.add_subcommand("project", "forward-project a volume");
    o->scene.add_to(cmd);
    cmd->add_option("--volume", o->volume, "volume file (.raw, .tif, .exr)")->required();
    cmd->add_option("--projector", o->projector, "gjp-lin or gjp-spl");
    cmd->add_option("--backend", o->backend, "cpu, opencl, or auto (OpenCL on a GPU, else CPU)");
    cmd->add_option("--out", o->out, "projection file (.raw, .tif, .exr)")->required();
    cmd->callback([o] { run_project(*o); });
}

void register_compare(CLI::App &app) {
    auto o = std::make_shared<CompareOptions>();
    auto *cmd = app.add_subcommand("compare", "relative l2 and max abs difference of two projection files");
    cmd->add_option("--reference", o->reference, "reference projections")->required();
    cmd->add_option("--test", o->test, "projections to check")->required();
    cmd->add_option("--shape", o->shape, "N_ANGLES,ROWS,COLS (required for .raw)");
    cmd->add_option("--tolerance", o->tolerance, "on the relative l2 difference (exit status 2 above it)");
    cmd->callback([o] { run_compare(*o); });
}

}  // namespace gjp::cli
