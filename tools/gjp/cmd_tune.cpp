// gjp tune: schedule-tuning experiments. Every candidate schedule (a sweep of
// the generator's schedule knobs and Halide's autoschedulers, tune_candidates.h)
// is compiled as its own library, loaded, checked against the built-in
// generic CPU variant before it is timed, and timed; the fastest that agrees,
// per (scene class, target), goes into schedules/tuned.json, which the build
// reads (cmake/GjpTunedSchedules.cmake). A tool, never a test.
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>

#include <nlohmann/json.hpp>

#include "cli.h"
#include "gjp/cross_validation.h"
#include "gjp/forward.h"
#include "gjp/library_loader.h"
#include "gjp/opencl_devices.h"
#include "gjp/phantom.h"
#include "gjp/registry.h"
#include "gjp/scene_analysis.h"
#include "machine.h"
#include "tune_candidates.h"
#include "tune_results.h"
#include "variant_compiler.h"

namespace fs = std::filesystem;

namespace gjp::cli {

namespace {

using tune::print_header;
using tune::print_row;
using tune::Result;
using tune::short_reason;

// The same tolerance as the reference tests: every correct schedule computes
// the same float32 sums up to FMA contraction and reassociation (~1e-6).
constexpr double kAgreementTolerance = 1e-5;

struct Options {
    SceneOptions scene;
    // The instruction set (avx2, avx512) or opencl; "" or host: the widest ISA this CPU runs.
    std::string model = "gjp-lin", target, out_dir = "gjp-tune";
    std::string tuned_file = GJP_TUNED_SCHEDULES_DEFAULT;
    int budget = 0;               // candidates (0: all)
    double budget_seconds = 0.0;  // no new candidate after this (0: no limit)
    int views = 0;                // timing subset (0: the target's default)
    int runs = 7;
    std::string only;        // candidates whose label contains this
    double min_gain = 0.05;  // a candidate must beat the default by this fraction
    bool write_tuned = true;
};

void run_tune(Options o) {
    if (!o.scene.geometry_file.empty() && o.scene.scene_name == "S128") o.scene.scene_name.clear();
    if (o.target.empty() || o.target == "host") o.target = to_string(widest_cpu_isa());
    if (o.target == "host-opencl") o.target = "opencl";
    if (o.target != "avx2" && o.target != "avx512" && o.target != "opencl")
        throw Error("--target must be avx2, avx512 or opencl (or host: the widest this CPU runs), got '" + o.target +
                    "'");
    const std::string halide_target = halide_target_of_isa(o.target);
    if (!cpu_runs_target(halide_target))
        throw Error("this CPU cannot run " + o.target + " code (" + halide_target + "): tune " + o.target +
                    " schedules on a machine that has it");
    const Scene full = o.scene.build();
    if (o.target == "opencl") require_opencl();
    const int views = o.views > 0 ? o.views : (o.target == "opencl" ? 24 : 90);
    const Scene scene = view_subset(full, views);
    const SceneTraits traits = analyse_scene(full);
    const std::string beam =
        full.beam == BeamKind::cone ? "cone" : "parallel";  // the generator's and tuned.json's word
    const int n = int(std::max({full.volume.shape[0], full.volume.shape[1], full.volume.shape[2]}));
    std::vector<tune::Candidate> candidates =
        tune::sweep(o.target, n, int(scene.n_angles()), autoscheduler_machine_params(),
                    traits.columns_share_in_plane_line, !traits.drives[2]);
    if (!o.only.empty())
        candidates.erase(std::remove_if(candidates.begin(), candidates.end(),
                                        [&](const tune::Candidate &c) {
                                            return !c.is_default && c.label.find(o.only) == std::string::npos;
                                        }),
                         candidates.end());

    std::fprintf(stderr, "rasterising the Shepp-Logan phantom on %s ...\n", shape_text(full.volume.shape).c_str());
    const Volume volume = shepp_logan(full.volume);
    // The reference: the built-in generic CPU variant of the model (itself
    // checked against the double-precision Algorithm 1 by the test suite).
    const Variant &reference_variant = find_variant({parse_kind<Model>(o.model), full.beam});
    const Projections reference = forward(volume, scene, reference_variant);
    // A small scene of the same beam (32^3, 8 views) that every candidate
    // must run too: a schedule that needs outputs at least as large as its
    // splits (an autoscheduler's ShiftInwards tails) would break built-in
    // variants on small scenes.
    const Scene small = view_subset(named_scene(full.beam == BeamKind::cone ? "S32" : "P32"), 8);
    const Volume small_volume = shepp_logan(small.volume);
    const Projections small_reference = forward(small_volume, small, reference_variant);

    fs::create_directories(o.out_dir);
    // A fast greedy search for Adams2019 (its default beam search takes
    // minutes per candidate on two cores).
    setenv("HL_BEAM_SIZE", "1", 0);
    std::printf(
        "gjp tune: %s, model %s, target %s; %zu candidates; timed on %s, warm-up then median of %d runs; "
        "checked against %s (rel l2 <= %g) there and on %s\n\n",
        full.name.c_str(), o.model.c_str(), o.target.c_str(), candidates.size(), scene.name.c_str(), o.runs,
        reference_variant.name.c_str(), kAgreementTolerance, small.name.c_str());
    print_header();
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<Result> results;
    std::map<std::string, std::unique_ptr<ForwardProjector>> default_runs;  // per scene class
    for (size_t i = 0; i < candidates.size(); i++) {
        if (o.budget > 0 && int(i) >= o.budget) break;
        if (o.budget_seconds > 0 && seconds_since(t0) > o.budget_seconds) {
            std::printf("(time budget of %.0f s spent: %zu of %zu candidates tried)\n", o.budget_seconds, i,
                        candidates.size());
            break;
        }
        Result r;
        r.candidate = candidates[i];
        r.scene_class =
            beam + "/" + to_string(r.candidate.form) + (r.candidate.params.count("driving_axes") ? "_xy" : "");
        char fn[64];
        std::snprintf(fn, sizeof fn, "gjp_tune_%02zu", i);
        r.function_name = fn;
        r.library_dir = (fs::path(o.out_dir) / "candidates" / fn).string();
        try {
            VariantRequest request;
            request.function_name = fn;
            request.target = halide_target;
            request.params = tune::generator_params(r.candidate, o.model, beam);
            request.autoscheduler = r.candidate.autoscheduler;
            request.describe = {{"tune_label", r.candidate.label}, {"scene_class", r.scene_class}};
            const auto c0 = std::chrono::steady_clock::now();
            try {
                compile_variant(request, r.library_dir);
            } catch (const Error &e) {
                r.compile_s = seconds_since(c0);
                throw Error(std::string("compile: ") + short_reason(e.what()));
            }
            r.compile_s = seconds_since(c0);
            const Variant &v = load_library(r.library_dir);
            ForwardProjector projector(v, scene, volume);
            projector.run();  // warm-up (and the run that is checked)
            const Agreement a = compare(reference, projector.result(), kAgreementTolerance);
            r.rel_l2 = a.rel_l2;
            if (!a.pass) throw Error("disagrees: " + a.summary());
            try {
                const Agreement on_small =
                    compare(small_reference, forward(small_volume, small, v), kAgreementTolerance);
                if (!on_small.pass) throw Error("disagrees: " + on_small.summary());
            } catch (const Error &e) {
                throw Error("on " + small.name + ": " + short_reason(e.what()));
            }
            ForwardProjector *reference_run = nullptr;
            if (r.candidate.is_default) {
                default_runs[r.scene_class] = std::make_unique<ForwardProjector>(v, scene, volume);
                default_runs[r.scene_class]->run();  // its warm-up
            } else if (default_runs.count(r.scene_class)) {
                reference_run = default_runs[r.scene_class].get();
            }
            std::vector<double> ms, default_ms;
            auto ms_per_projection = [&](ForwardProjector &p) {
                const auto s0 = std::chrono::steady_clock::now();
                p.run();
                return 1e3 * seconds_since(s0) / double(scene.n_angles());
            };
            for (int k = 0; k < std::max(o.runs, 1); k++) {
                ms.push_back(ms_per_projection(projector));
                if (reference_run) default_ms.push_back(ms_per_projection(*reference_run));
            }
            std::sort(ms.begin(), ms.end());
            r.median_ms = ms[ms.size() / 2];
            r.min_ms = ms.front();
            if (r.candidate.is_default) {
                r.default_median_ms = r.median_ms;
            } else if (!default_ms.empty()) {
                std::sort(default_ms.begin(), default_ms.end());
                r.default_median_ms = default_ms[default_ms.size() / 2];
            }
            if (r.default_median_ms > 0) r.vs_default = r.median_ms / r.default_median_ms;
            r.status = "ok";
        } catch (const Error &e) {
            r.reason = short_reason(e.what());
        }
        print_row(r, int(i));
        results.push_back(r);
    }

    // ---- The choice per scene class: the fastest candidate that agrees ----
    std::map<std::string, const Result *> defaults;
    const std::map<std::string, const Result *> best = tune::choose_per_scene_class(results, o.min_gain, defaults);
    std::printf(
        "\nagreeing candidates per scene class, fastest first (by their time over the default's in "
        "interleaved runs):\n\n");
    tune::print_agreeing(results);

    const std::string measured = machine_description();
    std::vector<nlohmann::json> chosen;
    std::printf("\nchosen schedules:\n");
    for (const auto &[scene_class, r] : best) {
        const Result *d = defaults.count(scene_class) ? defaults[scene_class] : nullptr;
        std::printf("  %s on %s: %s, %.3f ms per projection (median)", scene_class.c_str(), o.target.c_str(),
                    r->candidate.label.c_str(), r->median_ms);
        if (d && r->vs_default > 0)
            std::printf("; %.2fx the default's time in interleaved runs (default alone: %.3f ms)", r->vs_default,
                        d->median_ms);
        std::printf("\n");
        chosen.push_back({{"scene_class", scene_class},
                          {"target", o.target},
                          {"halide_target", halide_target},
                          {"model", o.model},
                          {"params", r->candidate.params},
                          {"autoscheduler", r->candidate.autoscheduler},
                          {"ms_per_projection", r->median_ms},
                          {"default_ms_per_projection",
                           r->default_median_ms > 0 ? nlohmann::json(r->default_median_ms) : nlohmann::json()},
                          {"time_over_default", r->vs_default > 0 ? nlohmann::json(r->vs_default) : nlohmann::json()},
                          {"scene", full.name},
                          {"measured", measured}});
    }

    // ---- Files: every candidate (CSV, JSON) and the choice ----------------
    const std::string stem = "tune_" + full.name.substr(full.name.find_last_of('/') + 1) + "_" + o.target;
    nlohmann::json all = {{"scene", full.name},
                          {"timed_on", scene.name},
                          {"model", o.model},
                          {"target", o.target},
                          {"runs", o.runs},
                          {"measured", measured},
                          {"reference", reference_variant.name},
                          {"tolerance", kAgreementTolerance},
                          {"candidates", nlohmann::json::array()},
                          {"chosen", chosen}};
    for (const Result &r : results) all["candidates"].push_back(tune::to_json(r));
    write_text_file((fs::path(o.out_dir) / (stem + ".csv")).string(), tune::results_csv(results));
    write_text_file((fs::path(o.out_dir) / (stem + ".json")).string(), all.dump(2) + "\n");
    std::printf("\nall candidates: %s/%s.{csv,json}; libraries and their schedules under %s/candidates/\n",
                o.out_dir.c_str(), stem.c_str(), o.out_dir.c_str());
    if (o.write_tuned && !chosen.empty()) {
        tune::update_tuned_file(o.tuned_file, chosen);
        std::printf("chosen schedules written to %s (reconfigure the build to use them)\n", o.tuned_file.c_str());
    }
    if (chosen.empty()) {
        std::printf("no candidate agreed with the reference\n");
        exit_status = 2;
    }
}

}  // namespace

void register_tune(CLI::App &app) {
    auto o = std::make_shared<Options>();
    o->scene.scene_name = "S128";
    auto *cmd = app.add_subcommand("tune", "schedule-tuning experiments: compile, check and time candidate schedules");
    o->scene.add_to(cmd);
    cmd->add_option("--model", o->model, "gjp-lin or gjp-spl");
    cmd->add_option("--target", o->target,
                    "avx2, avx512 or opencl: the schedules of that instruction set or backend (default: the widest "
                    "ISA this CPU runs); tuned.json keeps one entry per (scene class, target, model)");
    cmd->add_option("--out-dir", o->out_dir, "candidate libraries, CSV and JSON of every candidate");
    cmd->add_option("--budget", o->budget, "at most this many candidates (0: all)");
    cmd->add_option("--budget-seconds", o->budget_seconds, "start no candidate after this many seconds (0: no limit)");
    cmd->add_option("--views", o->views, "time on this many evenly spaced views (default 90 on the CPU, 24 on OpenCL)");
    cmd->add_option("--runs", o->runs, "timed runs per candidate, after one warm-up");
    cmd->add_option("--only", o->only, "only the candidates whose label contains this (and the defaults)");
    cmd->add_option("--min-gain", o->min_gain,
                    "keep the default unless a candidate is faster by this fraction (default 0.05: noise)");
    cmd->add_option("--tuned-file", o->tuned_file, "where the chosen schedules go");
    cmd->add_flag("!--no-write-tuned", o->write_tuned, "leave the tuning file alone");
    cmd->callback([o] { run_tune(*o); });
}

}  // namespace gjp::cli
