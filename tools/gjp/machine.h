#pragma once
// What the tools say about the machine they measured on.
#include <string>

namespace gjp::cli {

// /proc/cpuinfo's model name ("unknown CPU" where there is none).
std::string cpu_model_name();
// "<date UTC>, <CPU model>, <n> threads (shared machine)": the line a
// measurement records beside its figures.
std::string machine_description();
// The memory's bandwidth now, in GB/s: a STREAM-style triad a = b + s c over
// three float arrays of 64 MiB (past the last-level cache), one slice per
// hardware thread, the median of 5 passes after a first touch; 12 bytes per
// element (two reads and a write). On a shared VM it moves with the hour, as
// the projectors' memory-bound loops do: a figure to normalise them by.
double memory_triad_gb_per_s();
// Halide's autoscheduler machine parameters: "hardware threads,last-level
// cache bytes,40" (Halide's default balance).
std::string autoscheduler_machine_params();

}  // namespace gjp::cli
