#pragma once
// --memory-limit: how much memory gjp project and backproject may use. A run
// that does not fit in it (or that a variant's 32-bit indexing cannot take
// in one call) goes through the volume in z-slabs (gjp/slabs.h), reading and
// writing .raw volumes through memory maps slab by slab.
#include <CLI/CLI.hpp>

#include <string>

#include "gjp/slabs.h"

namespace gjp::cli {

// "8G", "512MiB", "1.5g", "3000000": a byte count (K, M, G, T are powers of
// 1024); Error naming the flag otherwise.
double parse_byte_count(const std::string &text, const std::string &flag);

// Bytes of the scene's projection stack (all its views).
double projection_stack_bytes(const Scene &scene);
// Bytes a run of the scene in one call holds: the volume in the file layout,
// its copy in the pipeline layout and the projection stack. Above the limit,
// gjp project and backproject go through z-slabs.
double one_call_bytes(const Scene &scene);

struct MemoryLimitOption {
    std::string text;  // as given; "" takes the default
    // beyond: what a run does past the limit (the option's help).
    void add_to(CLI::App *cmd, const std::string &beyond =
                                   "a larger run goes through the volume in z-slabs, .raw volumes "
                                   "memory-mapped");
    // The limit in bytes: as given, or half of physical memory.
    double bytes() const;
};

// The room for slabs of a volume written through a memory map, out of
// `free_bytes`: a slab's planes of the mapped output stay resident beside
// the slab's native copy until they are flushed, so each gets half.
inline double mapped_slab_room(double free_bytes) {
    return 0.5 * free_bytes;
}

// Settings for a slabbed run within `bytes`, whose progress goes to stderr
// as "<what>: slab k of n (z a .. b), t s"; after_slab (if given) runs
// after each one (a mapped file lets the slab's pages go).
SlabSettings slab_settings(double bytes, const std::string &what,
                           const std::function<void(const ZSlab &)> &after_slab = {});

}  // namespace gjp::cli
