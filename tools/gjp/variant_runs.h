#pragma once
// Runs of the built-in forward variants on a scene, each checked against the
// generic CPU variant of its model: what gjp demo and gjp validate print.
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "gjp/arrays.h"
#include "gjp/registry.h"
#include "gjp/scene.h"

namespace gjp::cli {

struct Run {
    const Variant *variant = nullptr;
    Projections result;
    double median_s = 0.0, min_s = 0.0;
};

// Which variants a run takes: every one that fits the scene, or the quick
// demo's: per model the runtime's pick on the CPU and the generic CPU variant
// it is checked against, and gjp-lin's OpenCL pick as the cross-backend
// check (OpenCL on a CPU, through PoCL, is slow: pencil-2x2 alone took 48 s of
// the full demo's 210 on the 2-core Xeon VM).
enum class Selection { every_variant, the_picks };

// Runs the selected variants that fit each scene (a warm-up and `runs` timed
// runs each, or those whose name contains `only`), prints one table; returns
// false if a variant disagrees with its generic CPU twin. `all` (if given)
// receives every run.
bool run_all_variants(const std::vector<std::pair<Scene, Volume>> &cases, int runs, bool with_opencl,
                      const std::string &only, std::vector<Run> *all, Selection selection = Selection::every_variant);

// The scene's volume: "shepp-logan" or "cylinder", with progress.
Volume scene_volume(const Scene &scene, const std::string &content);
// The cone-beam benchmark scene S<N> and its parallel-beam twin P<N>.
std::vector<Scene> scene_pair(const std::string &name);

}  // namespace gjp::cli
