// gjp check: the selected variants (by default every GPU variant: CUDA and
// OpenCL), forward projectors and backprojectors, each checked against the
// generic CPU variant of its model before it is timed. Made for the GPU kit
// (scripts/gpu-kit.sh, docs/gpu.md): a variant that cannot run (no CUDA
// device, no OpenCL device, a scene too large) is a row with its error and
// a non-zero exit status, never an abort, and the report (Markdown, JSON)
// holds whatever did run.
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <map>
#include <memory>
#include <new>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <nlohmann/json.hpp>

#include "cli.h"
#include "gjp/backward.h"
#include "gjp/cross_validation.h"
#include "gjp/forward.h"
#include "gjp/image_io.h"
#include "gjp/phantom.h"
#include "gjp/registry.h"
#include "gjp/scene_analysis.h"
#include "gjp/voxel_driven.h"
#include "variant_checker.h"

namespace gjp::cli {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct CheckOptions {
    SceneOptions scene;
    CheckSettings check;  // runs, tolerances, --no-check
    int views = 36;
    std::string only, backends = "gpu", content = "cylinder", out_dir;
    std::vector<std::string> variants;  // exact names
    bool no_forward = false, no_backward = false;
    std::string rows_out, volume_out, projections_out;
};

bool selected(const CheckOptions &o, const Variant &v) {
    if (!o.variants.empty() || !o.only.empty()) {
        if (std::find(o.variants.begin(), o.variants.end(), v.name) != o.variants.end()) return true;
        return contains_one_of(v.name, o.only);
    }
    for (const std::string &b : comma_list(o.backends))
        if (b == "all" || b == to_string(v.backend) || (b == "gpu" && v.backend != Backend::cpu)) return true;
    return false;
}

void run_check(const CheckOptions &o) {
    if (o.check.runs < 1) throw Error("--runs must be at least 1");
    if (o.views < 0) throw Error("--views must be 0 (all) or more");
    for (const std::string &b : comma_list(o.backends))
        if (b != "gpu" && b != "all" && b != "cpu" && b != "cuda" && b != "opencl")
            throw Error("--backend: '" + b + "' is not gpu, all, cpu, cuda or opencl");
    for (const std::string &name : o.variants) {
        const auto &all = compiled_variants();
        if (std::none_of(all.begin(), all.end(), [&](const Variant &v) { return v.name == name; }))
            throw Error("--variant: no compiled variant is named '" + name + "' (gjp info lists them)");
    }
    CheckOptions opt = o;
    if (opt.scene.scene_name.empty() && opt.scene.geometry_file.empty()) opt.scene.scene_name = "S64";
    const Scene scene = view_subset(opt.scene.build(), opt.views);
    if (!opt.rows_out.empty()) write_geometry_rows(opt.rows_out, scene);
    std::fprintf(stderr, "gjp check: %s, %s, %s detector, %s volume ...\n", scene.name.c_str(), to_string(scene.beam),
                 (std::to_string(scene.detector.rows) + "x" + std::to_string(scene.detector.cols)).c_str(),
                 shape_text(scene.volume.shape).c_str());
    Volume volume;
    if (opt.content == "cylinder") volume = cylinder(scene.volume, 1);  // the work does not depend on the content
    else if (opt.content == "shepp-logan") volume = shepp_logan(scene.volume, 1);
    else throw Error("--content must be cylinder or shepp-logan, got '" + opt.content + "'");
    if (!opt.volume_out.empty()) write_volume(opt.volume_out, volume);

    VariantChecker checker(opt.check, scene, volume);
    std::vector<CheckRow> rows;
    auto report = [&](const CheckRow &r) {
        std::fprintf(stderr, "  %-36s %-9s %s%s\n", r.name.c_str(), r.status.c_str(),
                     r.timed ? (fmt("%.3f", r.ms_median) + " ms/projection; ").c_str() : "", r.note.c_str());
        rows.push_back(r);
    };
    // A variant named exactly that cannot take the scene is an error row (it
    // was asked for); one picked by --backend or --only is left out.
    auto named = [&](const Variant &v) {
        return std::find(opt.variants.begin(), opt.variants.end(), v.name) != opt.variants.end();
    };
    auto unfit = [&](const Variant &v) {
        CheckRow r = row_of(v);
        r.status = "ERROR";
        r.note = "variant " + v.name + " (" + to_string(v.beam) + ", " + to_string(v.form) + " form) cannot run " +
                 scene.name + " (" + to_string(scene.beam) + ")";
        return r;
    };
    int considered = 0;
    for (const bool fwd : {true, false}) {
        if (fwd ? opt.no_forward : opt.no_backward) continue;
        for (const Variant &v : builtin_variants(fwd ? Direction::forward : Direction::backward)) {
            if (!selected(opt, v)) continue;
            if (!checker.can_run(v)) {
                if (named(v)) considered++, report(unfit(v));
                continue;
            }
            considered++;
            report(fwd ? checker.check_forward(v) : checker.check_backward(v));
        }
    }
    if (considered == 0)
        throw Error("no variant selected for " + scene.name + " (" +
                    (opt.variants.empty() && opt.only.empty() ? "--backend " + opt.backends : "--variant/--only") +
                    "; gjp info lists the variants, and which run on this CPU)");
    if (!opt.projections_out.empty()) {
        const Projections *p = checker.first_forward();
        if (!p) throw Error("--projections-out: no forward variant ran");
        write_projections(opt.projections_out, *p);
        std::fprintf(stderr, "wrote %s (%s)\n", opt.projections_out.c_str(), checker.first_forward_name().c_str());
    }

    int failed = 0;
    for (const CheckRow &r : rows) failed += r.status == "FAIL" || r.status == "ERROR";
    const std::string header =
        "gjp check: " + scene.name + ", " + shape_text(scene.volume.shape) + " volume (" + opt.content + "), " +
        std::to_string(scene.detector.rows) + "x" + std::to_string(scene.detector.cols) + " detector, " +
        std::to_string(scene.n_angles()) + " views; warm-up (the checked run) then " + std::to_string(opt.check.runs) +
        " timed runs; backprojectors fed " +
        (checker.backward_input_source().empty() ? std::string("-") : checker.backward_input_source()) + "; " +
        std::to_string(std::thread::hardware_concurrency()) + " hardware threads\n";
    std::string table =
        "| variant | direction | model | backend | check | rel. l2 | ms/projection (median) | ms/projection (min) | "
        "G ray-samples/s or GUPS | with the copy to the host | first call (upload, compile) | note |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const CheckRow &r : rows) {
        std::string note = r.note;
        std::replace(note.begin(), note.end(), '|', '/');
        std::replace(note.begin(), note.end(), '\n', ' ');
        table += "| " + r.name + " | " + to_string(r.direction) + " | " + to_string(r.model) + " | " +
                 to_string(r.backend) + " | " + r.status + " | " + fmt("%.2e", r.rel_l2) + " | " +
                 fmt("%.3f", r.ms_median) + " | " + fmt("%.3f", r.ms_min) + " | " + fmt("%.3f", r.rate) + " | " +
                 fmt("%.3f", r.ms_with_download) + " | " + fmt("%.3f", r.ms_first_call) + " | " + note + " |\n";
    }
    const std::string verdict =
        failed ? std::to_string(failed) + " of " + std::to_string(rows.size()) + " variants FAILED or could not run"
               : "every variant ran and agrees with its generic CPU twin (or is unchecked)";
    std::printf("\n%s\n%s\n%s\n", header.c_str(), table.c_str(), verdict.c_str());
    if (!opt.out_dir.empty()) {
        fs::create_directories(opt.out_dir);
        write_text_file(opt.out_dir + "/check.md", header + "\n" + table + "\n" + verdict + "\n");
        json j = {{"scene", scene.name},
                  {"volume_shape", scene.volume.shape},
                  {"detector", {scene.detector.rows, scene.detector.cols}},
                  {"views", scene.n_angles()},
                  {"runs", opt.check.runs},
                  {"content", opt.content},
                  {"backward_input", opt.no_backward ? "" : checker.backward_input_source()},
                  {"failed", failed},
                  {"rows", json::array()}};
        auto num = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
        for (const CheckRow &r : rows)
            j["rows"].push_back({{"name", r.name},
                                 {"direction", to_string(r.direction)},
                                 {"model", to_string(r.model)},
                                 {"backend", to_string(r.backend)},
                                 {"target", r.target},
                                 {"check", r.status},
                                 {"note", r.note},
                                 {"rel_l2", num(r.rel_l2)},
                                 {"max_abs", num(r.max_abs)},
                                 {"ms_per_projection_median", num(r.ms_median)},
                                 {"ms_per_projection_min", num(r.ms_min)},
                                 {"ms_per_projection_with_download", num(r.ms_with_download)},
                                 {"ms_per_projection_first_call", num(r.ms_first_call)},
                                 {r.direction == Direction::forward ? "g_ray_samples_per_s" : "gups", num(r.rate)}});
        write_text_file(opt.out_dir + "/check.json", j.dump(2) + "\n");
    }
    if (failed) exit_status = 2;
}

}  // namespace

void register_check(CLI::App &app) {
    auto o = std::make_shared<CheckOptions>();
    auto *cmd = app.add_subcommand("check",
                                   "GPU variants (or those named), forward and backward: each checked against its "
                                   "generic CPU twin, then timed (the GPU kit's run)");
    o->scene.add_to(cmd);
    cmd->add_option("--views", o->views, "evenly spaced views (default 36; 0: all)");
    cmd->add_option("--runs", o->check.runs, "timed runs after the checked warm-up (default 3)");
    cmd->add_option("--backend", o->backends,
                    "gpu (default: cuda and opencl), cuda, opencl, cpu or all; comma-separated");
    cmd->add_option("--only", o->only, "instead: the variants whose name contains one of these (comma-separated)");
    cmd->add_option("--variant", o->variants, "instead: this variant, by its exact name (repeatable)");
    cmd->add_flag("--no-forward", o->no_forward, "skip the forward projectors");
    cmd->add_flag("--no-backward", o->no_backward, "skip the backprojectors");
    cmd->add_flag("--no-check", o->check.no_check,
                  "time without the CPU references (large scenes: their CPU run would take minutes)");
    cmd->add_option("--content", o->content, "cylinder (default) or shepp-logan, rasterised with one sample per voxel");
    cmd->add_option("--tolerance", o->check.tolerance, "forward: relative l2 against the CPU twin (default 1e-5)");
    cmd->add_option("--backward-tolerance", o->check.backward_tolerance, "backward: the same (default 1e-4)");
    cmd->add_option("--out-dir", o->out_dir, "writes check.md and check.json there");
    cmd->add_option("--rows-out", o->rows_out, "writes the scene's geometry rows (the timed views) to this file");
    cmd->add_option("--volume-out", o->volume_out, "writes the volume to this file");
    cmd->add_option("--projections-out", o->projections_out, "writes the first forward result to this file");
    cmd->callback([o] { run_check(*o); });
}

}  // namespace gjp::cli
