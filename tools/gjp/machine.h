#pragma once
// What the tools say about the machine they measured on.
#include <string>

namespace gjp::cli {

// /proc/cpuinfo's model name ("unknown CPU" where there is none).
std::string cpu_model_name();
// "<date UTC>, <CPU model>, <n> threads (shared machine)": the line a
// measurement records beside its figures.
std::string machine_description();
// Halide's autoscheduler machine parameters: "hardware threads,last-level
// cache bytes,40" (Halide's default balance).
std::string autoscheduler_machine_params();

}  // namespace gjp::cli
