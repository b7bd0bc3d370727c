#pragma once
// What OpenCL the machine offers, probed through the ICD loader.
#include <string>
#include <vector>

namespace gjp {

struct OpenClDevice {
    std::string platform, device, type, version;
};

std::vector<OpenClDevice> opencl_devices();  // empty when no platform/device
bool opencl_available();
// Whether the OpenCL pipelines run on a CPU device (PoCL): every device the
// loader lists is one, or HL_OCL_DEVICE_TYPE asks for one. The registry then
// prefers the OpenCL variants scheduled for a CPU device.
bool opencl_runs_on_a_cpu();
// Throws Error("OpenCL backend requested but no OpenCL device ...") if absent.
void require_opencl();

}  // namespace gjp
