// gjp specialise: what specialisation buys. Per scene file, the generic
// variant and the scene's own (gjp compile's choices) are compiled by the same
// generator, timed in the same run on the same volume, and compared: ms per
// projection, shared-library size, agreement. Prints a Markdown table.
#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>

#include "cli.h"
#include "gjp/cross_validation.h"
#include "gjp/forward.h"
#include "gjp/library_loader.h"
#include "gjp/phantom.h"
#include "gjp/scene_analysis.h"
#include "gjp/scene_file.h"
#include "scene_compiler.h"

namespace fs = std::filesystem;

namespace gjp::cli {

namespace {

struct SpecialiseOptions {
    std::vector<std::string> scenes;
    std::string work = "gjp-specialise", out, tuning;
    int runs = 3;
};

double median_seconds(const Variant &v, const Scene &scene, const Volume &volume, int runs, Projections *result) {
    ForwardProjector projector(v, scene, volume);
    const std::vector<double> times = time_runs([&] { projector.run(); }, runs, WarmUp::first);
    *result = projector.result();
    return times[times.size() / 2];
}

void run_specialise(const SpecialiseOptions &o) {
    std::vector<std::string> lines;
    const std::string tuning = o.tuning.empty() ? default_tuning_file() : o.tuning;
    for (const std::string &file : o.scenes) {
        const SceneFile sf = read_scene_file(file);
        const Scene &scene = sf.scene;
        VariantRequest special = scene_variant_request(sf, "host", tuning);
        // The generic variant: the same model and beam, every axis, generic form, default schedule.
        VariantRequest generic;
        generic.function_name = special.function_name + "_generic";
        generic.params = {
            {"kernel", special.params["kernel"]}, {"beam", special.params["beam"]}, {"vector_width", "16"}};
        generic.target = special.target;
        generic.describe = {{"direction", "forward"}};
        std::fprintf(stderr, "%s: compiling the generic and the specialised (%s) variant ...\n", scene.name.c_str(),
                     special.describe.value("summary", std::string()).c_str());
        const CompiledVariant g = compile_variant(generic, (fs::path(o.work) / (scene.name + "-generic")).string());
        const CompiledVariant s = compile_variant(special, (fs::path(o.work) / (scene.name + "-specialised")).string());
        const Variant &gv = load_library(g.dir), &sv = load_library(s.dir);
        std::fprintf(stderr, "%s: rasterising the cylinder ...\n", scene.name.c_str());
        const Volume volume = cylinder(scene.volume);
        Projections pg, ps;
        std::fprintf(stderr, "%s: timing the generic variant (warm-up + %d runs) ...\n", scene.name.c_str(), o.runs);
        const double tg = median_seconds(gv, scene, volume, o.runs, &pg);
        std::fprintf(stderr, "%s: timing the specialised variant (warm-up + %d runs) ...\n", scene.name.c_str(),
                     o.runs);
        const double ts = median_seconds(sv, scene, volume, o.runs, &ps);
        const Agreement a = compare(pg, ps, 1e-5);
        const double n = double(scene.n_angles());
        char line[600];
        std::snprintf(line, sizeof line, "| %s | %s | %s | %.2f | %.2f | %.2fx | %.0f | %.0f | %.1e |",
                      scene.name.c_str(), special.describe["scene_class"].get<std::string>().c_str(),
                      special.params["driving_axes"].c_str(), 1e3 * tg / n, 1e3 * ts / n, tg / ts,
                      double(fs::file_size(g.shared_library)) / 1024.0,
                      double(fs::file_size(s.shared_library)) / 1024.0, a.rel_l2);
        lines.push_back(line);
        std::fprintf(stderr, "%s\n", line);  // each row as soon as it is measured
        if (!a.pass) {
            std::fprintf(stderr, "%s: the specialised variant disagrees: %s\n", scene.name.c_str(),
                         a.summary().c_str());
            exit_status = 2;
        }
    }
    std::string table =
        "| scene | class | driving axes | generic ms/projection | specialised ms/projection | speed-up | "
        "generic .so KiB | specialised .so KiB | rel l2 difference |\n|---|---|---|---|---|---|---|---|---|\n";
    for (const std::string &l : lines) table += l + "\n";
    std::printf("%s", table.c_str());
    if (!o.out.empty()) {
        std::ofstream f(o.out);
        f << table;
        if (!f) throw Error("cannot write " + o.out);
    }
}

}  // namespace

void register_specialise(CLI::App &app) {
    auto o = std::make_shared<SpecialiseOptions>();
    auto *cmd =
        app.add_subcommand("specialise", "generic against scene-specialised variants: time, size (Markdown table)");
    cmd->add_option("scenes", o->scenes, "scene files (JSON)")->required();
    cmd->add_option("--work", o->work, "where the libraries are compiled (default gjp-specialise)");
    cmd->add_option("--runs", o->runs, "timed runs after a warm-up (median)");
    cmd->add_option("--out", o->out, "also write the table to this Markdown file");
    cmd->add_option("--tuning", o->tuning, "tuned schedules (default: schedules/tuned.json)");
    cmd->callback([o] { run_specialise(*o); });
}

}  // namespace gjp::cli
