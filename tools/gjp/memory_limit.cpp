#include "memory_limit.h"

#include <cctype>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <memory>

#include "cli.h"
#include "gjp/error.h"
#include "gjp/plan.h"
#include "ranks.h"

namespace gjp::cli {

double parse_byte_count(const std::string &text, const std::string &flag) {
    size_t used = 0;
    double value = 0;
    try {
        value = std::stod(text, &used);
    } catch (const std::exception &) {
        used = 0;
    }
    std::string unit = text.substr(used);
    for (char &c : unit) c = char(std::toupper(static_cast<unsigned char>(c)));
    double scale = 0;
    if (unit.empty() || unit == "B") scale = 1;
    const char *prefixes = "KMGT";
    for (int k = 0; k < 4; k++) {
        const std::string p(1, prefixes[k]);
        if (unit == p || unit == p + "B" || unit == p + "IB") scale = std::pow(1024.0, k + 1);
    }
    if (used == 0 || scale == 0 || !std::isfinite(value) || value <= 0)
        throw Error(flag + ": '" + text + "' is not a positive byte count (such as 8G, 512M or 1000000)");
    return value * scale;
}

double projection_stack_bytes(const Scene &scene) {
    return 4.0 * double(scene.n_angles()) * double(scene.detector.rows) * double(scene.detector.cols);
}

double one_call_bytes(const Scene &scene) {
    return 4.0 * double(scene.volume.voxels()) + 4.0 * double(NativeLayout(scene).size()) +
           projection_stack_bytes(scene);
}

void MemoryLimitOption::add_to(CLI::App *cmd, const std::string &beyond) {
    cmd->add_option("--memory-limit", text,
                    "memory the run may use (8G, 512M, bytes; default half of physical memory); " + beyond);
}

double MemoryLimitOption::bytes() const {
    return text.empty() ? default_memory_limit() : parse_byte_count(text, "--memory-limit");
}

SlabSettings slab_settings(double bytes, const std::string &what,
                           const std::function<void(const ZSlab &)> &after_slab) {
    SlabSettings s;
    s.memory_bytes = bytes;
    const std::string who = Ranks::size() > 1 ? what + " (rank " + std::to_string(Ranks::rank()) + ")" : what;
    auto start = std::make_shared<std::chrono::steady_clock::time_point>(std::chrono::steady_clock::now());
    s.progress = [who, after_slab, start](size_t done, size_t count, const ZSlab &slab) {
        if (after_slab) after_slab(slab);
        std::fprintf(stderr, "%s: slab %zu of %zu (z %lld .. %lld), %.1f s\n", who.c_str(), done, count,
                     (long long)slab.z0, (long long)(slab.z0 + slab.nz - 1), seconds_since(*start));
    };
    return s;
}

}  // namespace gjp::cli
