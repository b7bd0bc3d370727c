// gjp demo: the main job: the runtime's picks on S128 with the phantom (--all: every variant).
#include <cstdio>
#include <filesystem>
#include <memory>

#include "cli.h"
#include "gjp/image_io.h"
#include "gjp/registry.h"
#include "variant_runs.h"

namespace gjp::cli {

namespace {

struct Options {
    std::string scene, content = "shepp-logan", out_dir = "gjp-demo";
    int runs = 3;
    int views = 0;  // evenly spaced views of the scene's 360 (0: all)
    bool cpu_only = false, all = false;
    std::string only;
};

void run_demo(const Options &o) {
    std::vector<Scene> scenes = scene_pair(o.scene);
    for (Scene &s : scenes) s = view_subset(s, o.views);
    const Volume volume = scene_volume(scenes[0], o.content);
    std::vector<Run> runs;
    const bool ok = run_all_variants({{scenes[0], volume}, {scenes[1], volume}}, o.runs, !o.cpu_only, o.only, &runs,
                                     o.all ? Selection::every_variant : Selection::the_picks);

    std::filesystem::create_directories(o.out_dir);
    for (const Run &r : runs) {
        if (r.variant->backend != Backend::cpu) continue;
        const std::string base = o.out_dir + "/" + r.variant->name;
        write_projections(base + ".tif", r.result);
        const Projections &p = r.result;
        for (int64_t angle : {int64_t(0), p.n_angles / 4}) {
            const std::string png = base + "_angle" + std::to_string(angle) + ".png";
            write_png(png, &p.data[size_t(angle * p.rows * p.cols)], p.rows, p.cols);
        }
    }
    std::printf("\nprojection stacks (TIFF) and images (PNG) of the CPU variants in %s/\n%s\n", o.out_dir.c_str(),
                o.cpu_only ? ""
                : ok       ? "every variant agrees with its generic CPU twin"
                           : "DISAGREEMENT between variants");
    if (!ok) exit_status = 2;
}

}  // namespace

void register_demo(CLI::App &app) {
    auto d = std::make_shared<Options>();
    d->scene = "S128";
    d->views = 36;  // --views 0 for all 360
    auto *de = app.add_subcommand(
        "demo", "the main job: the runtime's pick per model on S128 (and P128) with the phantom, checked");
    de->add_option("--views", d->views, "evenly spaced views of the 360 (default 36; 0: all)");
    de->add_option("--scene", d->scene, "S<N>");
    de->add_option("--runs", d->runs, "timed runs per variant, after one warm-up");
    de->add_option("--content", d->content, "shepp-logan or cylinder");
    de->add_option("--out-dir", d->out_dir, "where images and stacks go");
    de->add_flag("--cpu-only", d->cpu_only, "skip the OpenCL variants");
    de->add_flag("--all", d->all, "every variant on every backend, not only the picks (minutes)");
    de->add_option("--only", d->only, "run only the variants whose name contains this");
    de->callback([d] { run_demo(*d); });
}

}  // namespace gjp::cli
