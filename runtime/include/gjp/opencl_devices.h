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
// Throws Error("OpenCL backend requested but no OpenCL device ...") if absent.
void require_opencl();

}  // namespace gjp
