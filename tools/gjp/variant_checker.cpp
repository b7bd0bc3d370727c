#include "variant_checker.h"

#include <chrono>
#include <cstdio>
#include <functional>
#include <map>
#include <new>
#include <optional>

#include "cli.h"
#include "gjp/backward.h"
#include "gjp/cross_validation.h"
#include "gjp/forward.h"
#include "gjp/scene_analysis.h"
#include "gjp/voxel_driven.h"

namespace gjp::cli {

class VariantChecker::Impl {
public:
    Impl(const CheckSettings &o, const Scene &scene, const Volume &volume)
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

    CheckRow check_forward(const Variant &v) {
        CheckRow r = row_of(v);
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

    CheckRow check_backward(const Variant &v) {
        CheckRow r = row_of(v);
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

    // Any failure of the variant is its row's ERROR (a device that is not
    // there, a scene it cannot take, memory), never the end of the report.
    void guarded(CheckRow &r, const std::function<void()> &body) {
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
    bool judge(CheckRow &r, const Ref *ref, const std::string &ref_name, const std::string &why,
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

    void fill_times(CheckRow &r, const std::vector<double> &t, double work) const {
        r.timed = true;
        r.ms_median = 1e3 * t[t.size() / 2] / double(scene_.n_angles());
        r.ms_min = 1e3 * t.front() / double(scene_.n_angles());
        r.rate = work / t[t.size() / 2] * 1e-9;
    }

    const CheckSettings o_;
    const Scene &scene_;
    const Volume &volume_;
    const SceneTraits traits_;
    const double samples_, updates_;
    std::map<Model, Cached<Projections>> fwd_ref_;
    std::map<Model, Cached<Volume>> bwd_ref_;
    std::optional<Projections> bwd_input_, first_forward_;
    std::string bwd_input_source_, first_forward_name_;
};

CheckRow row_of(const Variant &v) {
    CheckRow r;
    r.name = v.name;
    r.direction = v.direction;
    r.model = v.model;
    r.backend = v.backend;
    r.target = v.target;
    return r;
}

VariantChecker::VariantChecker(const CheckSettings &settings, const Scene &scene, const Volume &volume)
    : impl_(std::make_unique<Impl>(settings, scene, volume)) {}
VariantChecker::~VariantChecker() = default;
CheckRow VariantChecker::check_forward(const Variant &v) {
    return impl_->check_forward(v);
}
CheckRow VariantChecker::check_backward(const Variant &v) {
    return impl_->check_backward(v);
}
bool VariantChecker::can_run(const Variant &v) const {
    return impl_->can_run(v);
}
const Projections *VariantChecker::first_forward() const {
    return impl_->first_forward();
}
const std::string &VariantChecker::first_forward_name() const {
    return impl_->first_forward_name();
}
const std::string &VariantChecker::backward_input_source() const {
    return impl_->backward_input_source();
}

}  // namespace gjp::cli
