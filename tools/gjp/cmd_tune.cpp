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
#include <ctime>
#include <filesystem>
#include <fstream>
#include <memory>
#include <thread>

#include <nlohmann/json.hpp>

#include "cli.h"
#include "gjp/cross_validation.h"
#include "gjp/forward.h"
#include "gjp/library_loader.h"
#include "gjp/opencl_devices.h"
#include "gjp/phantom.h"
#include "gjp/registry.h"
#include "gjp/scene_analysis.h"
#include "tune_candidates.h"
#include "variant_compiler.h"

namespace fs = std::filesystem;

namespace gjp::cli {

namespace {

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

struct Result {
    tune::Candidate candidate;
    std::string scene_class, function_name, status = "rejected", reason, library_dir;
    double compile_s = 0.0, rel_l2 = -1.0, median_ms = 0.0, min_ms = 0.0;
    // The default of the class timed in alternation with this candidate, and
    // the candidate's median over it: on a shared machine the load changes
    // from one candidate to the next, the ratio of interleaved runs much less.
    double default_median_ms = 0.0, vs_default = 0.0;
};

// The last line of a compiler or run error that says what went wrong.
std::string short_reason(const std::string &what) {
    std::string best, line;
    std::istringstream in(what);
    while (std::getline(in, line))
        if (line.find("rror") != std::string::npos || line.find("Condition failed") != std::string::npos) best = line;
    if (best.empty()) best = what.substr(0, what.find('\n'));
    if (best.size() > 160) best = best.substr(0, 157) + "...";
    return best;
}

std::string params_text(const std::map<std::string, std::string> &p) {
    std::string out;
    for (const auto &[k, v] : p) out += (out.empty() ? "" : " ") + k + "=" + v;
    return out;
}

std::string machine_description() {
    std::string model = "unknown CPU";
    std::ifstream cpuinfo("/proc/cpuinfo");
    std::string line;
    while (std::getline(cpuinfo, line))
        if (line.rfind("model name", 0) == 0) {
            model = line.substr(line.find(':') + 2);
            break;
        }
    char date[32];
    const std::time_t now = std::time(nullptr);
    std::strftime(date, sizeof date, "%Y-%m-%d %H:%M UTC", std::gmtime(&now));
    return std::string(date) + ", " + model + ", " + std::to_string(std::thread::hardware_concurrency()) +
           " threads (shared machine)";
}

// Autoscheduler machine parameters: hardware threads, last-level cache bytes,
// and Halide's default balance of 40.
std::string machine_params() {
    long cache = 0;
    for (int index = 3; index >= 0 && cache == 0; index--) {
        std::ifstream f("/sys/devices/system/cpu/cpu0/cache/index" + std::to_string(index) + "/size");
        std::string s;
        if (f >> s) cache = std::atol(s.c_str()) * (s.back() == 'M' ? 1 << 20 : s.back() == 'K' ? 1 << 10 : 1);
    }
    if (cache == 0) cache = 8 << 20;
    return std::to_string(std::max(1u, std::thread::hardware_concurrency())) + "," + std::to_string(cache) + ",40";
}

void print_row(const Result &r, int index) {
    char agreement[32] = "-", timing[64] = "-", ratio[32] = "-";
    if (r.rel_l2 >= 0) std::snprintf(agreement, sizeof agreement, "%.1e", r.rel_l2);
    if (r.status == "ok") std::snprintf(timing, sizeof timing, "%.3f / %.3f", r.median_ms, r.min_ms);
    if (r.vs_default > 0) std::snprintf(ratio, sizeof ratio, "%.2f", r.vs_default);
    std::printf(
        "| %2d | %-40s | %-20s | %6.1f | %7s | %-17s | %5s | %s |\n", index, r.candidate.label.c_str(),
        r.scene_class.c_str(), r.compile_s, agreement, timing, ratio,
        r.status == "ok" ? (r.candidate.is_default ? "ok (default)" : "ok") : ("rejected: " + r.reason).c_str());
    std::fflush(stdout);
}

void print_header() {
    std::printf(
        "| # | candidate | scene class | compile s | rel l2 | ms/projection median / min | x default "
        "(interleaved) | status |\n|---|---|---|---|---|---|---|---|\n");
}

nlohmann::json to_json(const Result &r) {
    return {{"label", r.candidate.label},
            {"scene_class", r.scene_class},
            {"form", to_string(r.candidate.form)},
            {"params", r.candidate.params},
            {"autoscheduler", r.candidate.autoscheduler},
            {"default", r.candidate.is_default},
            {"function_name", r.function_name},
            {"library_dir", r.library_dir},
            {"compile_s", r.compile_s},
            {"rel_l2", r.rel_l2},
            {"status", r.status},
            {"reason", r.reason},
            {"ms_per_projection_median", r.median_ms},
            {"ms_per_projection_min", r.min_ms},
            {"default_ms_per_projection_interleaved", r.default_median_ms},
            {"time_over_default", r.vs_default}};
}

std::string csv_field(const std::string &s) {
    std::string out = "\"";
    for (char c : s) out += c == '"' ? std::string("\"\"") : std::string(1, c);
    return out + "\"";
}

// Replaces the entries of the same (scene class, target, model) in the tuning
// file by the chosen ones, keeping every other entry.
void update_tuned_file(const std::string &path, const std::vector<nlohmann::json> &chosen) {
    nlohmann::json file = {{"schedules", nlohmann::json::array()}};
    if (fs::exists(path)) {
        std::ifstream f(path);
        try {
            f >> file;
        } catch (const nlohmann::json::exception &e) {
            throw Error(path + " is not valid JSON (" + e.what() + "); not overwritten");
        }
        if (!file.contains("schedules") || !file["schedules"].is_array())
            throw Error(path + " has no \"schedules\" list; not overwritten");
    }
    nlohmann::json kept = nlohmann::json::array();
    for (const nlohmann::json &e : file["schedules"]) {
        bool replaced = false;
        for (const nlohmann::json &c : chosen)
            replaced = replaced || (e.value("scene_class", "") == c["scene_class"] &&
                                    e.value("target", "") == c["target"] && e.value("model", "") == c["model"]);
        if (!replaced) kept.push_back(e);
    }
    for (const nlohmann::json &c : chosen) kept.push_back(c);
    file["schedules"] = kept;
    write_text(path, file.dump(2) + "\n");
}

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
        tune::sweep(o.target, n, int(scene.n_angles()), machine_params(), traits.columns_share_in_plane_line);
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
        r.scene_class = beam + "/" + to_string(r.candidate.form);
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
    std::map<std::string, const Result *> best, defaults;
    for (const Result &r : results) {
        if (r.status != "ok") continue;
        // By the interleaved ratio where there is one (the default of the
        // class ran), else by time.
        const auto faster = [](const Result &a, const Result &b) {
            return a.vs_default > 0 && b.vs_default > 0 ? a.vs_default < b.vs_default : a.median_ms < b.median_ms;
        };
        if (!best.count(r.scene_class) || faster(r, *best[r.scene_class])) best[r.scene_class] = &r;
        if (r.candidate.is_default) defaults[r.scene_class] = &r;
    }
    // On a shared machine a few per cent is noise: the default stays unless
    // a candidate beats it by more than --min-gain in the interleaved runs.
    for (auto &[scene_class, r] : best)
        if (defaults.count(scene_class) && r->vs_default > 1.0 - o.min_gain) r = defaults[scene_class];
    std::printf(
        "\nagreeing candidates per scene class, fastest first (by their time over the default's in "
        "interleaved runs):\n\n");
    print_header();
    std::vector<const Result *> sorted;
    for (const Result &r : results)
        if (r.status == "ok") sorted.push_back(&r);
    std::sort(sorted.begin(), sorted.end(), [](const Result *a, const Result *b) {
        if (a->scene_class != b->scene_class) return a->scene_class < b->scene_class;
        return a->vs_default > 0 && b->vs_default > 0 ? a->vs_default < b->vs_default : a->median_ms < b->median_ms;
    });
    for (const Result *r : sorted) print_row(*r, int(r - results.data()));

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
    std::string csv =
        "index,label,scene_class,params,autoscheduler,default,compile_s,rel_l2,status,reason,"
        "ms_per_projection_median,ms_per_projection_min,default_ms_interleaved,time_over_default\n";
    for (size_t i = 0; i < results.size(); i++) {
        const Result &r = results[i];
        all["candidates"].push_back(to_json(r));
        char nums[160];
        std::snprintf(nums, sizeof nums, "%.2f,%.3g", r.compile_s, r.rel_l2);
        char times[120];
        std::snprintf(times, sizeof times, "%.4f,%.4f,%.4f,%.4f", r.median_ms, r.min_ms, r.default_median_ms,
                      r.vs_default);
        csv += std::to_string(i) + "," + csv_field(r.candidate.label) + "," + r.scene_class + "," +
               csv_field(params_text(r.candidate.params)) + "," + r.candidate.autoscheduler + "," +
               (r.candidate.is_default ? "1" : "0") + "," + nums + "," + r.status + "," + csv_field(r.reason) + "," +
               times + "\n";
    }
    write_text((fs::path(o.out_dir) / (stem + ".csv")).string(), csv);
    write_text((fs::path(o.out_dir) / (stem + ".json")).string(), all.dump(2) + "\n");
    std::printf("\nall candidates: %s/%s.{csv,json}; libraries and their schedules under %s/candidates/\n",
                o.out_dir.c_str(), stem.c_str(), o.out_dir.c_str());
    if (o.write_tuned && !chosen.empty()) {
        update_tuned_file(o.tuned_file, chosen);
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
