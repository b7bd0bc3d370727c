#pragma once
// Volumes in z-slabs: forward and backward projections of a volume too large
// for one pipeline call (a variant built without large_buffers indexes at
// most 2 GiB per buffer) or for the memory a run may use, one slab of world z
// planes at a time.
//
// Why slabs need no overlap: projection is linear in the volume, and every
// pipeline reads a zero exterior of one voxel (its clipping admits sampling
// points up to one voxel beyond the outer voxel centres on the non-driving
// axes, docs/conventions.md). A sampling point between the last plane of one
// slab and the first of the next interpolates each slab's voxel against the
// other's zero, and the two halves add up to the whole volume's sample; on
// the driving axis each plane belongs to exactly one slab. So the forward
// projection of the whole volume is the sum of its slabs' projections, and
// the backprojection into a slab is that slab's part of the whole one (the
// transpose of the sum), both to float rounding.
//
// The volume is addressed in the file layout (x fastest, then y, then z), in
// which a slab is one contiguous block: a memory-mapped file
// (mapped_file.h) is read or written slab by slab and never held whole.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "plan.h"
#include "registry.h"
#include "scene.h"

namespace gjp {

// World z planes z0 .. z0 + nz - 1 of a volume.
struct ZSlab {
    int64_t z0 = 0, nz = 0;
};

// How a slabbed run may use memory, and whom it tells how far it got.
struct SlabSettings {
    // Bytes one slab's buffers may take (its bordered copy in the pipeline
    // layout, and for backprojections over several calls a second one that
    // sums them). A variant without large_buffers also keeps each buffer
    // under 2 GiB. Error when not even one plane fits.
    double memory_bytes = 0;
    // Views per pipeline call; 0: as many as keep the call's projection
    // stack under 2 GiB (without large_buffers) and within memory_bytes.
    int64_t views_per_call = 0;
    // At most this many z planes per slab (0: as many as memory_bytes allows).
    int64_t planes = 0;
    // Called after each slab: (slabs done, slabs in all, the slab).
    std::function<void(size_t done, size_t count, const ZSlab &)> progress;
};

// The slabs a run over `scene` with `variant` takes: equal ones from z = 0 up,
// the last one shorter where nz does not divide.
std::vector<ZSlab> plan_z_slabs(const Scene &scene, const Variant &variant, const SlabSettings &settings);
// nz planes cut into slabs of at most `planes` (the last one takes the rest).
std::vector<ZSlab> z_slabs(int64_t nz, int64_t planes);
// The scene of one slab: the same views and detector, its volume grid the
// slab's planes (the voxel centres where they are in the whole grid).
Scene slab_scene(const Scene &scene, const ZSlab &slab);
// The same along world axis `axis` (0, 1, 2): planes first .. first + planes - 1.
Scene slab_scene(const Scene &scene, int axis, int64_t first, int64_t planes);
// Whether `variant` can take the whole volume and projection stack in one call.
bool fits_one_call(const Scene &scene, const Variant &variant);

// The projections of `views` of a volume in the file layout (the scene's
// shape) into `out` (views.size() images of rows x cols, in the order of
// `views`), slab by slab. `variant` is a forward variant for the scene; a slab
// whose shape its form cannot take runs on the generic variant of its model.
void forward_in_slabs(const Variant &variant, const Scene &scene, const float *volume, const ViewSubset &views,
                      float *out, const SlabSettings &settings);
// The same with the volume's planes given a slab at a time (a file read by
// pages: image_io.h's VolumePages): the slab's planes in the file layout
// (slab.nz x Ny x Nx floats), valid until the next call. The slabs come in
// order, the largest first.
using SlabPlanes = std::function<const float *(const ZSlab &slab)>;
void forward_in_slabs(const Variant &variant, const Scene &scene, const SlabPlanes &planes, const ViewSubset &views,
                      float *out, const SlabSettings &settings);

// forward_in_slabs over the same views again and again (benchmarks), each
// slab copied into the pipeline layout and its plans built once, as
// ForwardProjector does for one call: it holds every slab's copy at once
// (the volume's size again, beyond the memory budget of `settings`, which
// sets only the slabs), where forward_in_slabs holds one at a time.
class SlabbedForwardProjector {
public:
    SlabbedForwardProjector(const Variant &variant, const Scene &scene, const float *volume,
                            const SlabSettings &settings);
    ~SlabbedForwardProjector();
    SlabbedForwardProjector(const SlabbedForwardProjector &) = delete;
    SlabbedForwardProjector &operator=(const SlabbedForwardProjector &) = delete;

    // All the scene's views into `out` (n_angles images of rows x cols), as
    // forward_in_slabs gives them.
    void run(float *out);
    size_t slab_count() const;

private:
    struct State;
    std::unique_ptr<State> state_;
};

// The backprojection of `projections` (views.size() images, in the order of
// `views`) into `volume` (the file layout, every voxel written), slab by slab.
void backward_in_slabs(const Variant &variant, const Scene &scene, const float *projections, const ViewSubset &views,
                       float *volume, const SlabSettings &settings);

// Volumes a call of the variant holds besides its output: the generic CPU
// transposes' partial volumes (gjp/backward_partials.h); a GPU's one
// scatter target.
int scratch_volumes(const Variant &variant);

// Physical memory of this machine in bytes (0 where it cannot be read), and
// the memory a run may use by default: half of it (4 GiB where unknown).
double physical_memory_bytes();
double default_memory_limit();

// "3.2 GiB", "512 MiB": a byte count as people read it.
std::string byte_text(double bytes);

}  // namespace gjp
