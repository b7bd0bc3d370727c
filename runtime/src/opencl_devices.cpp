#include "gjp/opencl_devices.h"

#define CL_TARGET_OPENCL_VERSION 120
#include <CL/cl.h>

#include <cstdlib>
#include <cstring>

#include "gjp/error.h"

namespace gjp {

namespace {

std::string platform_info(cl_platform_id p, cl_platform_info what) {
    char text[512] = {0};
    clGetPlatformInfo(p, what, sizeof text - 1, text, nullptr);
    return text;
}

std::string device_info(cl_device_id d, cl_device_info what) {
    char text[512] = {0};
    clGetDeviceInfo(d, what, sizeof text - 1, text, nullptr);
    return text;
}

}  // namespace

std::vector<OpenClDevice> opencl_devices() {
    std::vector<OpenClDevice> found;
    cl_uint n_platforms = 0;
    if (clGetPlatformIDs(0, nullptr, &n_platforms) != CL_SUCCESS || n_platforms == 0) return found;
    std::vector<cl_platform_id> platforms(n_platforms);
    clGetPlatformIDs(n_platforms, platforms.data(), nullptr);
    for (cl_platform_id p : platforms) {
        cl_uint n_devices = 0;
        if (clGetDeviceIDs(p, CL_DEVICE_TYPE_ALL, 0, nullptr, &n_devices) != CL_SUCCESS) continue;
        std::vector<cl_device_id> devices(n_devices);
        clGetDeviceIDs(p, CL_DEVICE_TYPE_ALL, n_devices, devices.data(), nullptr);
        for (cl_device_id d : devices) {
            cl_device_type type = 0;
            clGetDeviceInfo(d, CL_DEVICE_TYPE, sizeof type, &type, nullptr);
            const char *type_name = (type & CL_DEVICE_TYPE_GPU)           ? "GPU"
                                    : (type & CL_DEVICE_TYPE_CPU)         ? "CPU"
                                    : (type & CL_DEVICE_TYPE_ACCELERATOR) ? "accelerator"
                                                                          : "other";
            found.push_back({platform_info(p, CL_PLATFORM_NAME), device_info(d, CL_DEVICE_NAME), type_name,
                             device_info(d, CL_DEVICE_VERSION)});
        }
    }
    return found;
}

bool opencl_available() {
    static const bool available = !opencl_devices().empty();
    return available;
}

bool opencl_runs_on_a_cpu() {
    static const bool on_cpu = [] {
        // As Halide's OpenCL runtime chooses: HL_OCL_DEVICE_TYPE where set,
        // else a device of any type, and a machine with a GPU gives it one.
        const char *asked = std::getenv("HL_OCL_DEVICE_TYPE");
        if (asked && *asked) return std::strstr(asked, "cpu") != nullptr && std::strstr(asked, "gpu") == nullptr;
        const std::vector<OpenClDevice> devices = opencl_devices();
        if (devices.empty()) return false;
        for (const OpenClDevice &d : devices)
            if (d.type != "CPU") return false;
        return true;
    }();
    return on_cpu;
}

void require_opencl() {
    if (!opencl_available())
        throw Error(
            "OpenCL backend requested but no OpenCL device was found (is an ICD such as "
            "pocl-opencl-icd installed? `clinfo -l` lists what the loader sees)");
}

}  // namespace gjp
