#pragma once
// What OpenCL the machine offers, probed through the ICD loader, and which of
// its devices Halide's OpenCL runtime will run the pipelines on.
#include <optional>
#include <string>
#include <vector>

namespace gjp {

struct OpenClDevice {
    std::string platform, device, type, version;  // type: GPU, CPU, accelerator or other
    unsigned compute_units = 0;
};

struct OpenClPlatform {
    std::string name;
    std::vector<OpenClDevice> devices;
};

// The settings Halide's OpenCL runtime reads (unset: nullopt).
struct OpenClSettings {
    std::optional<std::string> platform_name;  // HL_OCL_PLATFORM_NAME: a substring of the platform's name
    std::optional<std::string> device_type;    // HL_OCL_DEVICE_TYPE: "cpu", "gpu" and/or "acc"
    std::optional<std::string> device_index;   // HL_GPU_DEVICE: an index among the devices of that type
    static OpenClSettings from_environment();
};

std::vector<OpenClPlatform> opencl_platforms();  // empty when the loader finds none
std::vector<OpenClDevice> opencl_devices();      // every platform's devices, in order (probed once)

// The device Halide's OpenCL runtime takes (create_opencl_context in its
// src/runtime/opencl.cpp): of its first four platforms, the first whose name
// contains HL_OCL_PLATFORM_NAME, or the first one; of that platform's devices
// of the types HL_OCL_DEVICE_TYPE names (all where unset), the one at
// HL_GPU_DEVICE, or the only one, or the last of those with the most compute
// units. None: *why (where given) says what stopped the choice.
std::optional<OpenClDevice> halide_opencl_device(const std::vector<OpenClPlatform> &platforms,
                                                 const OpenClSettings &settings, std::string *why = nullptr);
// ... on this machine, in this process's environment (probed once).
const std::optional<OpenClDevice> &opencl_pipeline_device();

bool opencl_available();  // the pipelines have a device
// Whether the OpenCL pipelines run on a CPU device (PoCL). The registry then
// prefers the OpenCL variants scheduled for a CPU device.
bool opencl_runs_on_a_cpu();
// Whether they run on a GPU (the CLI's --backend auto takes OpenCL then).
bool opencl_runs_on_a_gpu();
// Why the pipelines have no OpenCL device (empty where they have one).
std::string opencl_unavailable_reason();
// Throws Error("OpenCL backend requested but " + that reason) where they have none.
void require_opencl();

}  // namespace gjp
