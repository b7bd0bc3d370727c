#include "gjp/slabs.h"

#include <unistd.h>

#include <algorithm>
#include <climits>
#include <cmath>
#include <cstdio>
#include <memory>

#include "gjp/backward_partials.h"
#include "gjp/error.h"
#include "gjp/forward.h"
#include "gjp/plan.h"
#include "gjp/scene_analysis.h"
#include "parallel_for.h"

namespace gjp {

namespace {

bool indexes_32_bit(const Variant &variant) {
    return !has_large_buffers(variant);
}

// Views begin .. end - 1 of `views`, as a scene of their own (a plan per call
// keeps each call's checks to the stack it writes).
Scene with_views(const Scene &scene, const ViewSubset &views, size_t begin, size_t end) {
    Scene s = scene;
    s.views.clear();
    for (size_t i = begin; i < end; i++) {
        const int64_t k = views[i];
        if (k < 0 || k >= scene.n_angles())
            throw Error("view " + std::to_string(k) + " is not in the scene's " + std::to_string(scene.n_angles()) +
                        " views");
        s.views.push_back(scene.views[size_t(k)]);
    }
    return s;
}

double image_bytes(const Scene &scene) {
    return 4.0 * double(scene.detector.rows) * double(scene.detector.cols);
}

// The views one pipeline call takes: its stack under 2 GiB where the variant
// indexes 32-bit, and within a quarter of the memory (the slab takes the rest).
size_t views_per_call(const Scene &scene, const Variant &variant, const SlabSettings &settings, size_t n_views) {
    if (settings.views_per_call > 0) return std::min(n_views, size_t(settings.views_per_call));
    double most = 0.25 * settings.memory_bytes / image_bytes(scene);
    if (indexes_32_bit(variant)) most = std::min(most, double(INT32_MAX) / image_bytes(scene));
    return std::max<size_t>(1, std::min(n_views, size_t(std::max(1.0, most))));
}

// Bytes of one slab of `planes` planes in the pipeline layout.
double native_bytes(const Scene &scene, const AxisOrder &order, int64_t planes) {
    return 4.0 * double(NativeLayout(slab_scene(scene, {0, planes}), order).size());
}

// A plan of `variant` for a slab's scene, or of its model's generic variant
// where the variant's form cannot take the slab (a thin last slab, say).
template <typename Plan>
std::unique_ptr<Plan> slab_plan(const Variant &variant, const Scene &slab, const AxisOrder &order) {
    try {
        return std::make_unique<Plan>(variant, slab, order);
    } catch (const Error &) {
        if (runs_every_scene(variant)) throw;
    }
    return std::make_unique<Plan>(generic_variant_of(variant), slab, order);
}

// The detector rows whose rays may meet the slab's voxels in any of the
// scene's views, with their reach: the zero exterior one voxel beyond the
// outer centres. The box of those points projects inside the hull of its
// corners' projections (a line meets a convex box where it meets its
// shadow), so rows outside the corners' range read only zeros. All rows
// where a corner does not lie in front of the source.
DetectorRows rows_reaching(const Scene &scene, const ZSlab &slab) {
    const VolumeGrid &g = scene.volume;
    const int64_t rows = scene.detector.rows;
    const DetectorRows all{0, rows};
    using V = std::array<double, 3>;
    auto dot = [](const V &a, const V &b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; };
    auto minus = [](const V &a, const V &b) { return V{a[0] - b[0], a[1] - b[1], a[2] - b[2]}; };
    double lo = double(rows), hi = -1.0;
    for (const GeometryRow &view : scene.views) {
        const V source_or_ray{view[0], view[1], view[2]}, d{view[3], view[4], view[5]};
        const V u{view[6], view[7], view[8]}, v{view[9], view[10], view[11]};
        const V n{u[1] * v[2] - u[2] * v[1], u[2] * v[0] - u[0] * v[2], u[0] * v[1] - u[1] * v[0]};
        const double uu = dot(u, u), vv = dot(v, v), uv = dot(u, v), det = uu * vv - uv * uv;
        if (!(det > 0.0)) return all;
        for (int corner = 0; corner < 8; corner++) {
            const V p = g.voxel_centre(corner & 1 ? double(g.shape[0]) : -1.0, corner & 2 ? double(g.shape[1]) : -1.0,
                                       corner & 4 ? double(slab.z0 + slab.nz) : double(slab.z0 - 1));
            V q;  // where the ray through p meets the detector plane
            if (scene.beam == BeamKind::cone) {
                const double along = dot(minus(p, source_or_ray), n), to_detector = dot(minus(d, source_or_ray), n);
                if (!(along * to_detector > 0.0)) return all;
                const double t = to_detector / along;
                for (int k = 0; k < 3; k++)
                    q[size_t(k)] = source_or_ray[size_t(k)] + t * (p[size_t(k)] - source_or_ray[size_t(k)]);
            } else {
                const double along = dot(source_or_ray, n);
                if (along == 0.0) return all;
                const double t = dot(minus(d, p), n) / along;
                for (int k = 0; k < 3; k++) q[size_t(k)] = p[size_t(k)] + t * source_or_ray[size_t(k)];
            }
            const V e = minus(q, d);
            const double b = (uu * dot(e, v) - uv * dot(e, u)) / det;  // in units of v from the centre
            const double row = b + 0.5 * double(rows - 1);
            lo = std::min(lo, row);
            hi = std::max(hi, row);
        }
    }
    if (!std::isfinite(lo) || !std::isfinite(hi)) return all;
    // A row of margin each side for rounding.
    const int64_t first = std::max<int64_t>(0, int64_t(std::floor(lo)) - 1);
    const int64_t last = std::min<int64_t>(rows - 1, int64_t(std::ceil(hi)) + 1);
    return last < first ? DetectorRows{0, 0} : DetectorRows{first, last - first + 1};
}

// Adds rows `band` of `n` images (rows x cols each) of src into dst.
void add_rows_into(float *dst, const float *src, size_t n, int64_t rows, int64_t cols, const DetectorRows &band) {
    const size_t image = size_t(rows * cols), offset = size_t(band.first * cols), count = size_t(band.count * cols);
    detail::parallel_for(
        int64_t(n),
        [&](int64_t begin, int64_t end) {
            for (int64_t k = begin; k < end; k++)
                for (size_t i = 0; i < count; i++)
                    dst[size_t(k) * image + offset + i] += src[size_t(k) * image + offset + i];
        },
        /*grain=*/1);
}

// The scene with only rows `band` of its detector, as a detector of their
// own: its centre moved to the band's, so every pixel stays where it was.
Scene band_scene(const Scene &scene, const DetectorRows &band) {
    Scene s = scene;
    const double shift = double(band.first) + 0.5 * double(band.count - 1) - 0.5 * double(scene.detector.rows - 1);
    s.detector.rows = band.count;
    for (GeometryRow &view : s.views)
        for (int k = 0; k < 3; k++) view[size_t(3 + k)] += shift * view[size_t(9 + k)];
    return s;
}

size_t plane_floats(const Scene &scene) {
    return size_t(scene.volume.shape[0]) * size_t(scene.volume.shape[1]);
}

}  // namespace

double physical_memory_bytes() {
    const long pages = ::sysconf(_SC_PHYS_PAGES), page = ::sysconf(_SC_PAGESIZE);
    return pages > 0 && page > 0 ? double(pages) * double(page) : 0.0;
}

double default_memory_limit() {
    const double physical = physical_memory_bytes();
    return physical > 0 ? 0.5 * physical : 4.0 * double(1 << 30);
}

int scratch_volumes(const Variant &v) {
    if (v.direction != Direction::backward || v.model == Model::voxel_driven || v.form != Form::generic) return 0;
    return v.backend == Backend::cpu ? cpu_backward_workers : 1;
}

std::string byte_text(double bytes) {
    const char *unit[] = {"bytes", "KiB", "MiB", "GiB", "TiB"};
    int u = 0;
    while (bytes >= 1024.0 && u < 4) {
        bytes /= 1024.0;
        u++;
    }
    char text[48];
    std::snprintf(text, sizeof text, u == 0 ? "%.0f %s" : "%.2f %s", bytes, unit[u]);
    return text;
}

std::vector<ZSlab> z_slabs(int64_t nz, int64_t planes) {
    if (planes <= 0) throw Error("a slab needs at least one z plane");
    std::vector<ZSlab> slabs;
    for (int64_t z0 = 0; z0 < nz; z0 += planes) slabs.push_back({z0, std::min(planes, nz - z0)});
    return slabs;
}

Scene slab_scene(const Scene &scene, const ZSlab &slab) {
    return slab_scene(scene, 2, slab.z0, slab.nz);
}

Scene slab_scene(const Scene &scene, int axis, int64_t first, int64_t planes) {
    if (axis < 0 || axis > 2) throw Error("a slab is cut along x, y or z");
    const char *name = axis == 0 ? "x" : axis == 1 ? "y" : "z";
    const int64_t n = scene.volume.shape[size_t(axis)];
    if (planes <= 0 || first < 0 || first + planes > n)
        throw Error(std::string("slab ") + name + " " + std::to_string(first) + " .. " +
                    std::to_string(first + planes - 1) + " is not inside the volume's " + std::to_string(n) +
                    " planes");
    Scene s = scene;
    if (!s.weight_centre) s.weight_centre = scene.volume.offset;
    s.volume.shape[size_t(axis)] = planes;
    // The grid's centre moves to the slab's middle plane, so every voxel
    // centre stays where it is in the whole grid.
    double at[3] = {0, 0, 0};
    at[axis] = double(first) + 0.5 * double(planes - 1);
    s.volume.offset[size_t(axis)] = scene.volume.voxel_centre(at[0], at[1], at[2])[size_t(axis)];
    return s;
}

bool fits_one_call(const Scene &scene, const Variant &variant) {
    return !indexes_32_bit(variant) || !needs_large_buffers(scene);
}

namespace {

// The slabs of a run over n_views views.
std::vector<ZSlab> plan_z_slabs(const Scene &scene, const Variant &variant, const SlabSettings &settings,
                                size_t n_views) {
    const int64_t nz = scene.volume.shape[2];
    const AxisOrder order = pipeline_axes(scene);
    const size_t per_call = views_per_call(scene, variant, settings, n_views);
    // A forward run keeps one call's projections beside the slab; a backward
    // one over several calls sums them in a second slab.
    const bool forward = variant.direction == Direction::forward;
    const bool summed = !forward && per_call < n_views;
    const double stack = forward ? double(per_call) * image_bytes(scene) : 0.0;
    const int scratch = scratch_volumes(variant);
    const double slab_budget = (settings.memory_bytes - stack) / ((summed ? 2.0 : 1.0) + scratch);
    const Scene one_call = [&] {
        Scene s = scene;
        s.views.resize(std::min(s.views.size(), per_call));
        return s;
    }();
    auto fits = [&](int64_t planes) {
        if (native_bytes(scene, order, planes) > slab_budget) return false;
        if (!indexes_32_bit(variant)) return true;
        const Scene s = slab_scene(one_call, {0, planes});
        return !needs_large_buffers(s) &&
               native_bytes(scene, order, planes) * std::max(1, scratch) <= double(INT32_MAX);
    };
    if (!fits(1))
        throw Error("a memory budget of " + byte_text(settings.memory_bytes) +
                    " for the slabs is too small for one slab of the " + std::to_string(scene.volume.shape[0]) + "x" +
                    std::to_string(scene.volume.shape[1]) + "x" + std::to_string(nz) +
                    " volume: one z plane in the pipeline layout takes " +
                    byte_text(native_bytes(scene, order, 1) * ((summed ? 2.0 : 1.0) + scratch)) + " and each call's " +
                    std::to_string(per_call) + " projections " + byte_text(stack));
    // The largest slab that fits (the bytes grow with the planes).
    int64_t lo = 1, hi = nz;
    while (lo < hi) {
        const int64_t mid = lo + (hi - lo + 1) / 2;
        if (fits(mid)) lo = mid;
        else hi = mid - 1;
    }
    return z_slabs(nz, settings.planes > 0 ? std::min(lo, settings.planes) : lo);
}

}  // namespace

std::vector<ZSlab> plan_z_slabs(const Scene &scene, const Variant &variant, const SlabSettings &settings) {
    return plan_z_slabs(scene, variant, settings, size_t(scene.n_angles()));
}

namespace {

// What a slabbed run over `views` goes through: its slabs, the pipelines'
// axes of the whole scene (every slab's plans keep them), the views per call.
struct SlabRun {
    std::vector<ZSlab> slabs;
    AxisOrder order;
    size_t per_call = 0, image = 0, largest_slab = 0;  // floats of an image, of the first (largest) slab
    int64_t rows = 0, cols = 0;                        // the detector's
};

SlabRun prepare_run(const Variant &variant, const Scene &scene, const ViewSubset &views, const SlabSettings &settings,
                    Direction direction) {
    if (variant.direction != direction)
        throw Error("variant " + variant.name + " is not a " +
                    (direction == Direction::forward ? "forward projector" : "backprojector"));
    validate_scene(scene);
    SlabRun run;
    run.slabs = plan_z_slabs(scene, variant, settings, views.size());
    run.order = pipeline_axes(scene);
    run.per_call = views_per_call(scene, variant, settings, views.size());
    run.rows = scene.detector.rows, run.cols = scene.detector.cols;
    run.image = size_t(run.rows) * size_t(run.cols);
    run.largest_slab = NativeLayout(slab_scene(scene, run.slabs[0]), run.order).size();
    return run;
}

}  // namespace

void forward_in_slabs(const Variant &variant, const Scene &scene, const float *volume, const ViewSubset &views,
                      float *out, const SlabSettings &settings) {
    const size_t plane = plane_floats(scene);
    forward_in_slabs(
        variant, scene, [&](const ZSlab &slab) { return volume + size_t(slab.z0) * plane; }, views, out, settings);
}

namespace {

// One call of a slab's plan over views [begin, end) of the run: the first
// slab's into the stack itself where slabs take whole images, every other
// one added in (by rows: the rows its rays reach, into a stack that started
// at zero).
struct SlabCall {
    std::unique_ptr<ForwardPlan> plan;
    size_t begin = 0, end = 0;
    DetectorRows band;
    bool whole_images = false;
};

SlabCall plan_slab_call(const Variant &variant, const Scene &scene, const SlabRun &run, size_t s,
                        const ViewSubset &views, size_t begin, bool by_rows) {
    SlabCall c;
    c.begin = begin;
    c.end = std::min(views.size(), begin + run.per_call);
    const Scene call = with_views(slab_scene(scene, run.slabs[s]), views, c.begin, c.end);
    c.band = by_rows ? rows_reaching(call, {0, run.slabs[s].nz}) : DetectorRows{0, run.rows};
    c.whole_images = s == 0 && !by_rows;
    c.plan = slab_plan<ForwardPlan>(variant, call, run.order);
    return c;
}

void run_slab_call(const SlabCall &c, const float *native, const SlabRun &run, float *out,
                   std::vector<float> &partial) {
    if (c.band.count == 0) return;
    const size_t n = c.end - c.begin;
    float *images = out + c.begin * run.image;
    if (c.whole_images) {
        c.plan->forward(native, all_views(int64_t(n)), images);
    } else {
        partial.resize(n * run.image);
        c.plan->forward(native, all_views(int64_t(n)), partial.data(), c.band);
        add_rows_into(images, partial.data(), n, run.rows, run.cols, c.band);
    }
}

// Rows by band where several slabs add into one stack (on the CPU; a GPU
// call takes whole images).
bool slabs_by_rows(const SlabRun &run, const Variant &variant) {
    return run.slabs.size() > 1 && variant.backend == Backend::cpu;
}

}  // namespace

void forward_in_slabs(const Variant &variant, const Scene &scene, const SlabPlanes &planes, const ViewSubset &views,
                      float *out, const SlabSettings &settings) {
    const SlabRun run = prepare_run(variant, scene, views, settings, Direction::forward);
    // The slab in the pipeline layout (every float written: no zeroing first).
    std::unique_ptr<float[]> native(new float[run.largest_slab]);
    std::vector<float> partial;
    const bool by_rows = slabs_by_rows(run, variant);
    if (by_rows) std::fill(out, out + views.size() * run.image, 0.0f);
    for (size_t s = 0; s < run.slabs.size(); s++) {
        for (size_t begin = 0; begin < views.size(); begin += run.per_call) {
            const SlabCall call = plan_slab_call(variant, scene, run, s, views, begin, by_rows);
            // Once for all the slab's calls.
            if (begin == 0) call.plan->layout().from_file_layout(planes(run.slabs[s]), native.get());
            run_slab_call(call, native.get(), run, out, partial);
        }
        if (settings.progress) settings.progress(s + 1, run.slabs.size(), run.slabs[s]);
    }
}

struct SlabbedForwardProjector::State {
    SlabRun run;
    size_t n_views = 0;
    bool by_rows = false;
    std::vector<std::unique_ptr<float[]>> natives;  // per slab
    std::vector<std::vector<SlabCall>> calls;       // per slab
    std::vector<float> partial;
};

SlabbedForwardProjector::SlabbedForwardProjector(const Variant &variant, const Scene &scene, const float *volume,
                                                 const SlabSettings &settings)
    : state_(std::make_unique<State>()) {
    State &st = *state_;
    const ViewSubset views = all_views(scene.n_angles());
    st.run = prepare_run(variant, scene, views, settings, Direction::forward);
    st.n_views = views.size();
    st.by_rows = slabs_by_rows(st.run, variant);
    const size_t plane = plane_floats(scene);
    for (size_t s = 0; s < st.run.slabs.size(); s++) {
        std::vector<SlabCall> calls;
        for (size_t begin = 0; begin < views.size(); begin += st.run.per_call)
            calls.push_back(plan_slab_call(variant, scene, st.run, s, views, begin, st.by_rows));
        const NativeLayout &layout = calls.front().plan->layout();
        std::unique_ptr<float[]> native(new float[layout.size()]);
        layout.from_file_layout(volume + size_t(st.run.slabs[s].z0) * plane, native.get());
        st.natives.push_back(std::move(native));
        st.calls.push_back(std::move(calls));
    }
}

SlabbedForwardProjector::~SlabbedForwardProjector() = default;

size_t SlabbedForwardProjector::slab_count() const {
    return state_->run.slabs.size();
}

void SlabbedForwardProjector::run(float *out) {
    State &st = *state_;
    if (st.by_rows) std::fill(out, out + st.n_views * st.run.image, 0.0f);
    for (size_t s = 0; s < st.calls.size(); s++)
        for (const SlabCall &call : st.calls[s]) run_slab_call(call, st.natives[s].get(), st.run, out, st.partial);
}

void backward_in_slabs(const Variant &variant, const Scene &scene, const float *projections, const ViewSubset &views,
                       float *volume, const SlabSettings &settings) {
    const SlabRun run = prepare_run(variant, scene, views, settings, Direction::backward);
    const std::vector<ZSlab> &slabs = run.slabs;
    const size_t per_call = run.per_call, image = run.image;
    // The plans write the interior only: no zeroing (a border, never read).
    std::unique_ptr<float[]> native(new float[run.largest_slab]), partial;
    for (size_t s = 0; s < slabs.size(); s++) {
        const Scene slab = slab_scene(scene, slabs[s]);
        const NativeLayout layout(slab, run.order);
        for (size_t begin = 0; begin < views.size(); begin += per_call) {
            const size_t end = std::min(views.size(), begin + per_call);
            Scene call = with_views(slab, views, begin, end);
            const float *images = projections + begin * image;
            // A ray-driven transpose adds each ray into the voxels it meets:
            // the rows whose rays miss the slab (rows_reaching) add nothing,
            // and are left out, as the forward slabs leave them out; the
            // band's rows are read where they lie. (The voxel-driven
            // backprojector reads where its voxels project.)
            if (variant.model != Model::voxel_driven) {
                const DetectorRows band = rows_reaching(call, {0, slabs[s].nz});
                if (band.count == 0) {
                    if (begin == 0)
                        layout.for_each_line(
                            [&](size_t line, size_t, int64_t n) { std::fill_n(native.get() + line, size_t(n), 0.0f); });
                    continue;
                }
                call = band_scene(call, band);
                images += size_t(band.first * scene.detector.cols);
            }
            const auto plan = slab_plan<BackwardPlan>(variant, call, run.order);
            if (begin == 0) {
                plan->backward(images, int64_t(image), all_views(int64_t(end - begin)), native.get());
            } else {
                if (!partial) partial.reset(new float[run.largest_slab]);
                plan->backward(images, int64_t(image), all_views(int64_t(end - begin)), partial.get());
                layout.for_each_line([&](size_t line, size_t, int64_t n) {
                    for (int64_t z = 0; z < n; z++) native[line + size_t(z)] += partial[line + size_t(z)];
                });
            }
        }
        layout.to_file_layout(native.get(), volume + size_t(slabs[s].z0) * plane_floats(scene));
        if (settings.progress) settings.progress(s + 1, slabs.size(), slabs[s]);
    }
}

}  // namespace gjp
