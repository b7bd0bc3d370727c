#include "gjp/opencl_devices.h"

#define CL_TARGET_OPENCL_VERSION 120
#include <CL/cl.h>

#include <algorithm>
#include <cstdlib>
#include <string_view>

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

std::optional<std::string> environment(const char *name) {
    const char *value = std::getenv(name);
    return value ? std::optional<std::string>(value) : std::nullopt;
}

bool contains(std::string_view text, std::string_view part) {
    return text.find(part) != std::string_view::npos;
}

std::string names_of(const std::vector<OpenClPlatform> &platforms) {
    std::string names;
    for (const OpenClPlatform &p : platforms) names += (names.empty() ? "" : ", ") + p.name;
    return names;
}

}  // namespace

OpenClSettings OpenClSettings::from_environment() {
    return {environment("HL_OCL_PLATFORM_NAME"), environment("HL_OCL_DEVICE_TYPE"), environment("HL_GPU_DEVICE")};
}

std::vector<OpenClPlatform> opencl_platforms() {
    std::vector<OpenClPlatform> found;
    cl_uint n_platforms = 0;
    if (clGetPlatformIDs(0, nullptr, &n_platforms) != CL_SUCCESS || n_platforms == 0) return found;
    std::vector<cl_platform_id> platforms(n_platforms);
    clGetPlatformIDs(n_platforms, platforms.data(), nullptr);
    for (cl_platform_id p : platforms) {
        OpenClPlatform platform{platform_info(p, CL_PLATFORM_NAME), {}};
        cl_uint n_devices = 0;
        if (clGetDeviceIDs(p, CL_DEVICE_TYPE_ALL, 0, nullptr, &n_devices) == CL_SUCCESS && n_devices > 0) {
            std::vector<cl_device_id> devices(n_devices);
            clGetDeviceIDs(p, CL_DEVICE_TYPE_ALL, n_devices, devices.data(), nullptr);
            for (cl_device_id d : devices) {
                cl_device_type type = 0;
                cl_uint units = 0;
                clGetDeviceInfo(d, CL_DEVICE_TYPE, sizeof type, &type, nullptr);
                clGetDeviceInfo(d, CL_DEVICE_MAX_COMPUTE_UNITS, sizeof units, &units, nullptr);
                const char *type_name = (type & CL_DEVICE_TYPE_GPU)           ? "GPU"
                                        : (type & CL_DEVICE_TYPE_CPU)         ? "CPU"
                                        : (type & CL_DEVICE_TYPE_ACCELERATOR) ? "accelerator"
                                                                              : "other";
                platform.devices.push_back({platform.name, device_info(d, CL_DEVICE_NAME), type_name,
                                            device_info(d, CL_DEVICE_VERSION), units});
            }
        }
        found.push_back(std::move(platform));
    }
    return found;
}

std::optional<OpenClDevice> halide_opencl_device(const std::vector<OpenClPlatform> &platforms,
                                                 const OpenClSettings &settings, std::string *why) {
    auto none = [&](const std::string &reason) {
        if (why) *why = reason;
        return std::optional<OpenClDevice>();
    };
    if (platforms.empty()) return none("the OpenCL loader lists no platform");
    // Halide asks the loader for at most four platforms.
    const auto seen_end = platforms.begin() + std::ptrdiff_t(std::min<size_t>(4, platforms.size()));
    auto platform = platforms.begin();
    if (settings.platform_name) {
        platform = std::find_if(platforms.begin(), seen_end,
                                [&](const OpenClPlatform &p) { return contains(p.name, *settings.platform_name); });
        if (platform == seen_end)
            return none("HL_OCL_PLATFORM_NAME='" + *settings.platform_name + "' matches none of the platforms (" +
                        names_of({platforms.begin(), seen_end}) + ")");
    }
    std::vector<const OpenClDevice *> of_type;
    const std::string asked = settings.device_type.value_or("");
    const bool any_type = !contains(asked, "cpu") && !contains(asked, "gpu") && !contains(asked, "acc");
    for (const OpenClDevice &d : platform->devices)
        if (any_type || (contains(asked, "cpu") && d.type == "CPU") || (contains(asked, "gpu") && d.type == "GPU") ||
            (contains(asked, "acc") && d.type == "accelerator"))
            of_type.push_back(&d);
    if (of_type.empty())
        return none("the platform " + platform->name + " has no device" +
                    (any_type ? std::string() : " of the type HL_OCL_DEVICE_TYPE='" + asked + "' asks for"));
    int index = -1;
    if (settings.device_index) {
        index = std::atoi(settings.device_index->c_str());
    } else if (of_type.size() == 1) {
        index = 0;
    } else {
        unsigned most = 0;
        for (size_t i = 0; i < of_type.size(); i++)
            if (of_type[i]->compute_units >= most) index = int(i), most = of_type[i]->compute_units;
    }
    if (index < 0 || size_t(index) >= of_type.size())
        return none("HL_GPU_DEVICE='" + settings.device_index.value_or("") + "' is not one of the " +
                    std::to_string(of_type.size()) + " devices of the platform " + platform->name);
    return *of_type[size_t(index)];
}

namespace {
// The loader is asked once per process: its platforms, and the device the
// pipelines take among them.
struct PipelineDevice {
    std::vector<OpenClPlatform> platforms;
    std::optional<OpenClDevice> device;
    std::string why;
};
const PipelineDevice &pipeline_device() {
    static const PipelineDevice chosen = [] {
        PipelineDevice d;
        d.platforms = opencl_platforms();
        d.device = halide_opencl_device(d.platforms, OpenClSettings::from_environment(), &d.why);
        return d;
    }();
    return chosen;
}
}  // namespace

std::vector<OpenClDevice> opencl_devices() {
    std::vector<OpenClDevice> all;
    for (const OpenClPlatform &p : pipeline_device().platforms)
        all.insert(all.end(), p.devices.begin(), p.devices.end());
    return all;
}

const std::optional<OpenClDevice> &opencl_pipeline_device() {
    return pipeline_device().device;
}

bool opencl_available() {
    return opencl_pipeline_device().has_value();
}

bool opencl_runs_on_a_cpu() {
    return opencl_available() && opencl_pipeline_device()->type == "CPU";
}

bool opencl_runs_on_a_gpu() {
    return opencl_available() && opencl_pipeline_device()->type == "GPU";
}

std::string opencl_unavailable_reason() {
    const PipelineDevice &d = pipeline_device();
    if (d.device) return "";
    if (d.platforms.empty())
        return "no OpenCL device was found (is an ICD such as pocl-opencl-icd installed? `clinfo -l` lists what the "
               "loader sees)";
    return "Halide's OpenCL runtime would find no device: " + d.why;
}

void require_opencl() {
    const std::string why = opencl_unavailable_reason();
    if (!why.empty()) throw Error("OpenCL backend requested but " + why);
}

}  // namespace gjp
