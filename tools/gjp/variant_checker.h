#pragma once
// One variant run, checked against the generic CPU variant of its model
// (computed once per model), then timed: the rows of gjp check.
#include <cmath>
#include <memory>
#include <string>

#include "gjp/arrays.h"
#include "gjp/registry.h"
#include "gjp/scene.h"

namespace gjp::cli {

struct CheckRow {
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

// A row naming the variant, not yet run.
CheckRow row_of(const Variant &v);

struct CheckSettings {
    int runs = 3;  // timed runs after the checked warm-up
    // Forward: float32 sums of the same samples in another order and FMA
    // contraction (measured ~5e-7 relative, as `gjp validate`). Backward: the
    // GPU's atomic adds sum each voxel's contributions in whatever order the
    // rays arrive, over every view.
    double tolerance = 1e-5, backward_tolerance = 1e-4;
    bool no_check = false;  // time only
};

// Any failure of a variant (a device that is not there, a scene it cannot
// take, memory) is its row's ERROR, never an exception.
class VariantChecker {
public:
    VariantChecker(const CheckSettings &settings, const Scene &scene, const Volume &volume);
    ~VariantChecker();
    CheckRow check_forward(const Variant &v);
    CheckRow check_backward(const Variant &v);
    bool can_run(const Variant &v) const;
    // The first forward result that agreed (or was unchecked), for --projections-out.
    const Projections *first_forward() const;
    const std::string &first_forward_name() const;
    // What the backprojectors were fed: a reference's name, or "ones".
    const std::string &backward_input_source() const;

private:
    class Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace gjp::cli
