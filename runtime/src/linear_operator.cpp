// The linear-operator pair of a reconstruction: the view subsets, the
// forward and backward plans behind one operator, and the default
// backprojector of a model.
#include <algorithm>
#include <string>

#include "gjp/error.h"
#include "gjp/reconstruction.h"
#include "gjp/scene_analysis.h"

namespace gjp {

Scene restrict_views(const Scene &scene, const ViewSubset &views) {
    Scene s = scene;
    s.views.clear();
    for (int64_t k : views) {
        if (k < 0 || k >= scene.n_angles())
            throw Error("view " + std::to_string(k) + " is not in the scene's " + std::to_string(scene.n_angles()) +
                        " views");
        s.views.push_back(scene.views[size_t(k)]);
    }
    return s;
}

std::vector<ViewSubset> ordered_subsets(int64_t n_angles, int64_t n_subsets) {
    if (n_subsets < 1 || n_subsets > n_angles)
        throw Error("the number of subsets must be between 1 and the number of views (" + std::to_string(n_angles) +
                    "), got " + std::to_string(n_subsets));
    // Bit-reversed order of the subset index: consecutive subsets far apart in angle.
    int bits = 0;
    while ((int64_t(1) << bits) < n_subsets) bits++;
    std::vector<int64_t> order;
    for (int64_t i = 0; i < (int64_t(1) << bits); i++) {
        int64_t r = 0;
        for (int b = 0; b < bits; b++)
            if (i & (int64_t(1) << b)) r |= int64_t(1) << (bits - 1 - b);
        if (r < n_subsets) order.push_back(r);
    }
    std::vector<ViewSubset> subsets;
    for (int64_t j : order) {
        ViewSubset s;
        for (int64_t k = j; k < n_angles; k += n_subsets) s.push_back(k);
        subsets.push_back(s);
    }
    return subsets;
}

// ---- the variant pair ----------------------------------------------------

ProjectorPair::ProjectorPair(const Scene &scene, const Variant &forward, const Variant &backward)
    : ProjectorPair(scene, forward, backward, pipeline_axes(scene)) {}

ProjectorPair::ProjectorPair(const Scene &scene, const Variant &forward, const Variant &backward,
                             const AxisOrder &order)
    : forward_(forward, scene, order), backward_(backward, scene, order) {}

void ProjectorPair::forward(const float *native_volume, const ViewSubset &views, float *out) const {
    forward_.forward(native_volume, views, out);
}

void ProjectorPair::backward(const float *projections, const ViewSubset &views, float *native_volume) const {
    backward_.backward(projections, views, native_volume);
}

bool ProjectorPair::matched() const {
    return backward_.variant().model == forward_.variant().model;
}

Projections LinearOperator::forward(const Volume &volume, const ViewSubset &views) const {
    const std::vector<float> native = layout().from_volume(volume);
    Projections out(int64_t(views.size()), rows(), cols());
    forward(native.data(), views, out.data.data());
    return out;
}

Volume LinearOperator::backward(const Projections &projections, const ViewSubset &views) const {
    check_projection_stack(projections, views.size(), rows(), cols());
    std::vector<float> native = layout().zeros();
    backward(projections.data.data(), views, native.data());
    return layout().to_volume(native.data());
}

const Variant &default_backprojector(Model model, const Scene &scene, Backend backend, int64_t views_per_call) {
    VariantQuery q{model, scene, backend, Direction::backward};
    q.views_per_call = views_per_call;
    if (const Variant *v = query_variant(q)) return *v;
    return find_variant({Model::voxel_driven, scene, backend, Direction::backward});
}

}  // namespace gjp
