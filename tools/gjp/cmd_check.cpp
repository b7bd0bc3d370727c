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

namespace gjp::cli {

namespace {

namespace fs = std::filesystem;
using nlohmann::json;

struct CheckOptions {
    SceneOptions scene;
    int views = 36, runs = 3;
    std::string only, backends = "gpu", content = "cylinder", out_dir;
    std::vector<std::string> variants;  // exact names
    bool no_forward = false, no_backward = false, no_check = false;
    // Forward: float32 sums of the same samples in another order and FMA
    // contraction (measured ~5e-7 relative, as `gjp validate`). Backward: the
    // GPU's atomic adds sum each voxel's contributions in whatever order the
    // rays arrive, over every view.
    double tolerance = 1e-5, backward_tolerance = 1e-4;
    std::string rows_out, volume_out, projections_out;
};

struct Row {
    std::string name;
    Direction direction = Direction::forward;
    Model model = Model::gjp_lin;
    Backend backend = Backend::cpu;
    std::string target;
    std::string status;  // reference, PASS, FAIL, ERROR, UNCHECKED
    std::string note;    // the agreement, or the error
    double rel_l2 = NAN, max_abs = NAN;
    double ms_median = NAN, ms_min = NAN, rate = NAN;  // rate: G ray-samples/s or GUPS
    // Host transfers, apart from the device-resident times above: the first
    // call (its inputs' upload, and on a GPU the kernels' compilation), and a
    // call followed by the copy of its output back to the host (median).
    double ms_first_call = NAN, ms_with_download = NAN;
    bool timed = false;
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

class Checker {
public:
    Checker(const CheckOptions &o, const Scene &scene, const Volume &volume)
        : o_(o),
          scene_(scene),
          volume_(volume),
          traits_(analyse_scene(scene)),
          samples_(count_ray_samples(scene)),
          updates_(double(scene.volume.voxels()) * double(scene.n_angles())) {}

    // The generic CPU forward result of a model (computed once), or nullptr
    // with the reason in *why.
    const Projections *forward_reference(Model model, std::string *why) {
        auto it = fwd_ref_.find(model);
        if (it == fwd_ref_.end()) {
            Cached<Projections> c;
            const Variant *twin = query_variant({model, scene_.beam});
            if (o_.no_check) {
                c.why = "not checked here (--no-check)";
            } else if (!twin) {
                c.why = "no generic CPU variant of " + to_string(model);
            } else {
                c.name = twin->name;
                try {
                    std::fprintf(stderr, "  reference %s ...\n", twin->name.c_str());
                    c.value = forward(volume_, scene_, *twin);
                } catch (const Error &e) {
                    c.why = "reference " + twin->name + " cannot run this scene: " + e.what();
                }
            }
            it = fwd_ref_.emplace(model, std::move(c)).first;
        }
        if (why) *why = it->second.why;
        return it->second.value ? &*it->second.value : nullptr;
    }

    // The projections every backprojector gets: gjp-lin's CPU reference where
    // it runs, else the first forward result of this run, else ones (the
    // sensitivity image: still a check of every ray's weights).
    const Projections &backward_input() {
        if (!bwd_input_) {
            if (const Projections *p = forward_reference(Model::gjp_lin, nullptr)) {
                bwd_input_ = *p;
                bwd_input_source_ = fwd_ref_[Model::gjp_lin].name;
            } else if (first_forward_) {
                bwd_input_ = *first_forward_;
                bwd_input_source_ = first_forward_name_;
            } else {
                bwd_input_ = Projections(scene_.n_angles(), scene_.detector.rows, scene_.detector.cols, 1.0f);
                bwd_input_source_ = "ones";
            }
        }
        return *bwd_input_;
    }
    const std::string &backward_input_source() const { return bwd_input_source_; }

    const Volume *backward_reference(const Variant &v, std::string *why) {
        auto it = bwd_ref_.find(v.model);
        if (it == bwd_ref_.end()) {
            Cached<Volume> c;
            const Variant *twin = query_variant({v.model, scene_.beam, Backend::cpu, Direction::backward});
            if (o_.no_check) {
                c.why = "not checked here (--no-check)";
            } else if (!twin) {
                c.why = "no generic CPU backprojector of " + to_string(v.model);
            } else {
                c.name = twin->name;
                try {
                    std::fprintf(stderr, "  reference %s ...\n", twin->name.c_str());
                    c.value = back(*twin, backward_input());
                } catch (const Error &e) {
                    c.why = "reference " + twin->name + " cannot run this scene: " + e.what();
                }
            }
            it = bwd_ref_.emplace(v.model, std::move(c)).first;
        }
        *why = it->second.why;
        return it->second.value ? &*it->second.value : nullptr;
    }

    Row check_forward(const Variant &v) {
        Row r = describe(v);
        guarded(r, [&] {
            ForwardProjector p(v, scene_, volume_);
            const auto t0 = std::chrono::steady_clock::now();
            p.run();  // warm-up: kernel compilation, upload; its result is the one checked
            r.ms_first_call = 1e3 * seconds_since(t0) / double(scene_.n_angles());
            const Projections result = p.result();
            std::string why;
            const Projections *ref = forward_reference(v.model, &why);
            if (!judge(r, ref, fwd_ref_[v.model].name, why, [&] { return compare(*ref, result, o_.tolerance); }))
                return;
            if (!first_forward_) {  // (one that agrees, or is unchecked: what --projections-out writes)
                first_forward_ = result;
                first_forward_name_ = v.name;
            }
            const std::vector<double> t = time_runs([&] { p.run(); }, o_.runs, WarmUp::done_by_caller);
            fill_times(r, t, samples_);
            const std::vector<double> with_download =
                time_runs([&] { (void)p.run(), (void)p.result(); }, o_.runs, WarmUp::done_by_caller);
            r.ms_with_download = 1e3 * with_download[with_download.size() / 2] / double(scene_.n_angles());
        });
        return r;
    }

    Row check_backward(const Variant &v) {
        Row r = describe(v);
        guarded(r, [&] {
            const Projections &input = backward_input();
            std::unique_ptr<BackProjector> matched;
            std::unique_ptr<VoxelDrivenBackprojector> gather;
            if (v.model == Model::voxel_driven) gather = std::make_unique<VoxelDrivenBackprojector>(v, scene_, input);
            else matched = std::make_unique<BackProjector>(v, scene_, input);
            auto run = [&] { matched ? matched->run() : gather->run(); };
            auto download = [&] { return matched ? matched->result() : gather->result(); };
            const auto t0 = std::chrono::steady_clock::now();
            run();  // warm-up
            r.ms_first_call = 1e3 * seconds_since(t0) / double(scene_.n_angles());
            const Volume result = download();
            std::string why;
            const Volume *ref = backward_reference(v, &why);
            if (!judge(r, ref, bwd_ref_[v.model].name, why,
                       [&] { return compare(*ref, result, o_.backward_tolerance); }))
                return;
            fill_times(r, time_runs(run, o_.runs, WarmUp::done_by_caller), updates_);
            const std::vector<double> with_download =
                time_runs([&] { run(), (void)download(); }, o_.runs, WarmUp::done_by_caller);
            r.ms_with_download = 1e3 * with_download[with_download.size() / 2] / double(scene_.n_angles());
        });
        return r;
    }

    bool can_run(const Variant &v) const { return v.beam == scene_.beam && variant_can_run(v, traits_); }
    const Projections *first_forward() const { return first_forward_ ? &*first_forward_ : nullptr; }
    const std::string &first_forward_name() const { return first_forward_name_; }

private:
    template <typename T>
    struct Cached {
        std::optional<T> value;
        std::string name, why;
    };

    Volume back(const Variant &v, const Projections &p) {
        if (v.model == Model::voxel_driven) {
            VoxelDrivenBackprojector b(v, scene_, p);
            b.run();
            return b.result();
        }
        BackProjector b(v, scene_, p);
        b.run();
        return b.result();
    }

    Row describe(const Variant &v) const {
        Row r;
        r.name = v.name;
        r.direction = v.direction;
        r.model = v.model;
        r.backend = v.backend;
        r.target = v.target;
        return r;
    }

    // Any failure of the variant is its row's ERROR (a device that is not
    // there, a scene it cannot take, memory), never the end of the report.
    void guarded(Row &r, const std::function<void()> &body) {
        try {
            body();
        } catch (const Error &e) {
            r.status = "ERROR";
            r.note = e.what();
        } catch (const std::bad_alloc &) {
            r.status = "ERROR";
            r.note = "out of host memory";
        }
    }

    // Fills the agreement; false when the variant is not to be timed (FAIL).
    template <typename Ref>
    bool judge(Row &r, const Ref *ref, const std::string &ref_name, const std::string &why,
               const std::function<Agreement()> &agree) {
        if (ref_name == r.name) {
            r.status = "reference";
            r.note = "the generic CPU variant (what the others are checked against)";
            return true;
        }
        if (!ref) {
            r.status = "UNCHECKED";
            r.note = why;
            return true;
        }
        const Agreement a = agree();
        r.rel_l2 = a.rel_l2;
        r.max_abs = a.max_abs;
        r.status = a.pass ? "PASS" : "FAIL";
        r.note = "against " + ref_name + ": " + a.summary();
        return a.pass;  // a wrong result's time means nothing
    }

    void fill_times(Row &r, const std::vector<double> &t, double work) const {
        r.timed = true;
        r.ms_median = 1e3 * t[t.size() / 2] / double(scene_.n_angles());
        r.ms_min = 1e3 * t.front() / double(scene_.n_angles());
        r.rate = work / t[t.size() / 2] * 1e-9;
    }

    const CheckOptions &o_;
    const Scene &scene_;
    const Volume &volume_;
    const SceneTraits traits_;
    const double samples_, updates_;
    std::map<Model, Cached<Projections>> fwd_ref_;
    std::map<Model, Cached<Volume>> bwd_ref_;
    std::optional<Projections> bwd_input_, first_forward_;
    std::string bwd_input_source_, first_forward_name_;
};

void run_check(const CheckOptions &o) {
    if (o.runs < 1) throw Error("--runs must be at least 1");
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

    Checker checker(opt, scene, volume);
    std::vector<Row> rows;
    auto report = [&](const Row &r) {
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
        Row r;
        r.name = v.name;
        r.direction = v.direction;
        r.model = v.model;
        r.backend = v.backend;
        r.target = v.target;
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
    for (const Row &r : rows) failed += r.status == "FAIL" || r.status == "ERROR";
    const std::string header =
        "gjp check: " + scene.name + ", " + shape_text(scene.volume.shape) + " volume (" + opt.content + "), " +
        std::to_string(scene.detector.rows) + "x" + std::to_string(scene.detector.cols) + " detector, " +
        std::to_string(scene.n_angles()) + " views; warm-up (the checked run) then " + std::to_string(opt.runs) +
        " timed runs; backprojectors fed " +
        (checker.backward_input_source().empty() ? std::string("-") : checker.backward_input_source()) + "; " +
        std::to_string(std::thread::hardware_concurrency()) + " hardware threads\n";
    std::string table =
        "| variant | direction | model | backend | check | rel. l2 | ms/projection (median) | ms/projection (min) | "
        "G ray-samples/s or GUPS | with the copy to the host | first call (upload, compile) | note |\n"
        "|---|---|---|---|---|---|---|---|---|---|---|---|\n";
    for (const Row &r : rows) {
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
        write_text(opt.out_dir + "/check.md", header + "\n" + table + "\n" + verdict + "\n");
        json j = {{"scene", scene.name},
                  {"volume_shape", scene.volume.shape},
                  {"detector", {scene.detector.rows, scene.detector.cols}},
                  {"views", scene.n_angles()},
                  {"runs", opt.runs},
                  {"content", opt.content},
                  {"backward_input", opt.no_backward ? "" : checker.backward_input_source()},
                  {"failed", failed},
                  {"rows", json::array()}};
        auto num = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
        for (const Row &r : rows)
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
        write_text(opt.out_dir + "/check.json", j.dump(2) + "\n");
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
    cmd->add_option("--runs", o->runs, "timed runs after the checked warm-up (default 3)");
    cmd->add_option("--backend", o->backends,
                    "gpu (default: cuda and opencl), cuda, opencl, cpu or all; comma-separated");
    cmd->add_option("--only", o->only, "instead: the variants whose name contains one of these (comma-separated)");
    cmd->add_option("--variant", o->variants, "instead: this variant, by its exact name (repeatable)");
    cmd->add_flag("--no-forward", o->no_forward, "skip the forward projectors");
    cmd->add_flag("--no-backward", o->no_backward, "skip the backprojectors");
    cmd->add_flag("--no-check", o->no_check,
                  "time without the CPU references (large scenes: their CPU run would take minutes)");
    cmd->add_option("--content", o->content, "cylinder (default) or shepp-logan, rasterised with one sample per voxel");
    cmd->add_option("--tolerance", o->tolerance, "forward: relative l2 against the CPU twin (default 1e-5)");
    cmd->add_option("--backward-tolerance", o->backward_tolerance, "backward: the same (default 1e-4)");
    cmd->add_option("--out-dir", o->out_dir, "writes check.md and check.json there");
    cmd->add_option("--rows-out", o->rows_out, "writes the scene's geometry rows (the timed views) to this file");
    cmd->add_option("--volume-out", o->volume_out, "writes the volume to this file");
    cmd->add_option("--projections-out", o->projections_out, "writes the first forward result to this file");
    cmd->callback([o] { run_check(*o); });
}

}  // namespace gjp::cli
