// A projector pair on a volume cut into blocks along the pipelines' x
// (reconstruction.h's BlockedPair).
#include <algorithm>
#include <climits>

#include "gjp/error.h"
#include "gjp/forward.h"
#include "gjp/reconstruction.h"
#include "gjp/slabs.h"
#include "parallel_for.h"

namespace gjp {

namespace {

// Block b's scene: its planes of the pipelines' x (world axis order.world[0]).
Scene block_scene(const Scene &scene, const NativeLayout &layout, int64_t b) {
    return slab_scene(scene, layout.order.world[0], layout.block_first_x(b), layout.block(b).shape[0]);
}

// The pair of a block, or of the models' generic variants where a form cannot
// take the block's shape (a thin last block, say).
std::unique_ptr<ProjectorPair> block_pair(const Scene &block, const Variant &forward, const Variant &backward,
                                          const AxisOrder &order) {
    try {
        return std::make_unique<ProjectorPair>(block, forward, backward, order);
    } catch (const Error &) {
        if (runs_every_scene(forward) && runs_every_scene(backward)) throw;
    }
    return std::make_unique<ProjectorPair>(block, generic_variant_of(forward), generic_variant_of(backward), order);
}

}  // namespace

BlockedPair::BlockedPair(const Scene &scene, const Variant &forward, const Variant &backward, int64_t planes)
    : scene_(scene), layout_(scene) {
    validate_scene(scene);
    if (planes < 1) throw Error("a block needs at least one plane");
    layout_.block_x = std::min(planes, layout_.shape[0]);
    for (int64_t b = 0; b < layout_.blocks(); b++)
        blocks_.push_back(block_pair(block_scene(scene, layout_, b), forward, backward, layout_.order));
}

BlockedPair::~BlockedPair() = default;

void BlockedPair::forward(const float *native_volume, const ViewSubset &views, float *out) const {
    const size_t n = views.size() * size_t(rows() * cols());
    blocks_[0]->forward(native_volume + layout_.block_offset(0), views, out);
    if (blocks_.size() == 1) return;
    std::vector<float> partial(n);
    for (size_t b = 1; b < blocks_.size(); b++) {
        blocks_[b]->forward(native_volume + layout_.block_offset(int64_t(b)), views, partial.data());
        detail::parallel_for(int64_t(n), [&](int64_t begin, int64_t end) {
            for (int64_t i = begin; i < end; i++) out[i] += partial[size_t(i)];
        });
    }
}

void BlockedPair::backward(const float *projections, const ViewSubset &views, float *native_volume) const {
    for (size_t b = 0; b < blocks_.size(); b++)
        blocks_[b]->backward(projections, views, native_volume + layout_.block_offset(int64_t(b)));
}

bool BlockedPair::matched() const {
    return std::all_of(blocks_.begin(), blocks_.end(), [](const auto &p) { return p->matched(); });
}

int64_t block_planes(const Scene &scene, const Variant &forward, const Variant &backward, double scratch_bytes) {
    validate_scene(scene);
    NativeLayout whole(scene);
    const bool narrow = !has_large_buffers(forward) || !has_large_buffers(backward);
    const int scratch = std::max(scratch_volumes(forward), scratch_volumes(backward));
    auto fits = [&](int64_t planes) {
        whole.block_x = planes;
        const NativeLayout one = whole.block(0);
        const double bytes = 4.0 * double(one.size());
        if (narrow && (bytes > double(INT32_MAX) || needs_large_buffers(block_scene(scene, whole, 0)))) return false;
        return scratch_bytes <= 0.0 || double(scratch) * bytes <= scratch_bytes;
    };
    if (!fits(1))
        throw Error("not even one plane of the " + std::to_string(scene.volume.shape[0]) + "x" +
                    std::to_string(scene.volume.shape[1]) + "x" + std::to_string(scene.volume.shape[2]) +
                    " volume fits one call of " + forward.name + " / " + backward.name +
                    (narrow ? " (at most 2 GiB per buffer, the projection stack included)" : "") +
                    (scratch > 0 ? " within " + byte_text(scratch_bytes) + " of partial volumes" : ""));
    int64_t lo = 1, hi = whole.shape[0];
    while (lo < hi) {
        const int64_t mid = lo + (hi - lo + 1) / 2;
        if (fits(mid)) lo = mid;
        else hi = mid - 1;
    }
    return lo;
}

}  // namespace gjp
