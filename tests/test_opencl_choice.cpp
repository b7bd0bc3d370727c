// Which OpenCL device the pipelines run on: gjp's copy of the rule of
// Halide's OpenCL runtime (opencl_devices.h), on made-up machines, and on this
// machine against the device Halide itself opens.
#define CL_TARGET_OPENCL_VERSION 120
#include <CL/cl.h>
#include <gtest/gtest.h>

#include "HalideRuntime.h"
#include "HalideRuntimeOpenCL.h"

#include <string>
#include <vector>

#include "gjp/opencl_devices.h"

// Halide's OpenCL runtime (in the pipelines' objects): the context it made
// by its own choice of platform and device.
extern "C" int halide_acquire_cl_context(void *user_context, cl_context *ctx, cl_command_queue *q, bool create);
extern "C" int halide_release_cl_context(void *user_context);

namespace gjp {
namespace {

OpenClPlatform platform(const std::string &name, std::vector<std::pair<std::string, unsigned>> devices) {
    OpenClPlatform p{name, {}};
    int i = 0;
    for (const auto &[type, units] : devices)
        p.devices.push_back({name, name + " device " + std::to_string(i++), type, "OpenCL 3.0", units});
    return p;
}

const OpenClPlatform pocl = platform("Portable Computing Language", {{"CPU", 2}});
const OpenClPlatform nvidia = platform("NVIDIA CUDA", {{"GPU", 132}});

std::string chosen(const std::vector<OpenClPlatform> &platforms, const OpenClSettings &settings = {}) {
    std::string why;
    const std::optional<OpenClDevice> d = halide_opencl_device(platforms, settings, &why);
    return d ? d->device : "none: " + why;
}

TEST(OpenClChoice, TakesTheFirstPlatformWhateverDevicesTheOthersHave) {
    EXPECT_EQ(chosen({pocl}), "Portable Computing Language device 0");
    EXPECT_EQ(chosen({nvidia, pocl}), "NVIDIA CUDA device 0");
    // A GPU on a later platform is not where the pipelines run.
    EXPECT_EQ(chosen({pocl, nvidia}), "Portable Computing Language device 0");
}

TEST(OpenClChoice, FollowsThePlatformNameAsASubstring) {
    OpenClSettings s;
    s.platform_name = "NVIDIA";
    EXPECT_EQ(chosen({pocl, nvidia}, s), "NVIDIA CUDA device 0");
    s.platform_name = "Portable";
    EXPECT_EQ(chosen({nvidia, pocl}, s), "Portable Computing Language device 0");
    s.platform_name = "No Such Platform";
    const std::string none = chosen({pocl, nvidia}, s);
    EXPECT_NE(none.find("HL_OCL_PLATFORM_NAME='No Such Platform'"), std::string::npos) << none;
    EXPECT_NE(none.find("Portable Computing Language, NVIDIA CUDA"), std::string::npos) << none;
    // Halide asks for four platforms: a fifth is never taken.
    const std::vector<OpenClPlatform> five = {pocl, pocl, pocl, pocl, nvidia};
    EXPECT_EQ(chosen(five, s).rfind("none: ", 0), 0u);
    s.platform_name = "NVIDIA";
    EXPECT_EQ(chosen(five, s).rfind("none: ", 0), 0u);
}

TEST(OpenClChoice, FollowsTheDeviceType) {
    const OpenClPlatform mixed = platform("Mixed", {{"GPU", 8}, {"CPU", 2}, {"accelerator", 4}});
    OpenClSettings s;
    s.device_type = "cpu";
    EXPECT_EQ(chosen({mixed}, s), "Mixed device 1");
    s.device_type = "acc";
    EXPECT_EQ(chosen({mixed}, s), "Mixed device 2");
    s.device_type = "gpu";
    const std::string none = chosen({pocl}, s);
    EXPECT_NE(none.find("no device of the type HL_OCL_DEVICE_TYPE='gpu'"), std::string::npos) << none;
    // A value naming no type means any type, as for Halide.
    s.device_type = "fpga";
    EXPECT_EQ(chosen({pocl}, s), "Portable Computing Language device 0");
}

TEST(OpenClChoice, TakesTheDeviceWithTheMostComputeUnitsOrTheOneAtTheIndex) {
    const OpenClPlatform two = platform("Two", {{"GPU", 20}, {"GPU", 80}, {"GPU", 80}, {"GPU", 10}});
    EXPECT_EQ(chosen({two}), "Two device 2");  // ties: the later one
    OpenClSettings s;
    s.device_index = "0";
    EXPECT_EQ(chosen({two}, s), "Two device 0");
    s.device_index = "4";
    const std::string none = chosen({two}, s);
    EXPECT_NE(none.find("HL_GPU_DEVICE='4' is not one of the 4 devices"), std::string::npos) << none;
    EXPECT_EQ(chosen({}).rfind("none: the OpenCL loader lists no platform", 0), 0u);
}

// On this machine: the device gjp expects is the one Halide's runtime opens.
TEST(OpenClChoice, AgreesWithTheDeviceHalideOpens) {
    if (!opencl_available()) GTEST_SKIP() << "no OpenCL device";
    // A device buffer makes Halide load OpenCL and open its device.
    float data[16] = {0};
    halide_dimension_t dim = {0, 16, 1, 0};
    halide_buffer_t buffer = {};
    buffer.host = reinterpret_cast<uint8_t *>(data);
    buffer.type = halide_type_t(halide_type_float, 32);
    buffer.dimensions = 1;
    buffer.dim = &dim;
    ASSERT_EQ(halide_device_malloc(nullptr, &buffer, halide_opencl_device_interface()), 0);
    cl_context ctx = nullptr;
    cl_command_queue q = nullptr;
    ASSERT_EQ(halide_acquire_cl_context(nullptr, &ctx, &q, false), 0);
    ASSERT_NE(ctx, nullptr);
    cl_device_id device = nullptr;
    ASSERT_EQ(clGetContextInfo(ctx, CL_CONTEXT_DEVICES, sizeof device, &device, nullptr), CL_SUCCESS);
    char name[512] = {0};
    clGetDeviceInfo(device, CL_DEVICE_NAME, sizeof name - 1, name, nullptr);
    cl_platform_id platform_id = nullptr;
    clGetDeviceInfo(device, CL_DEVICE_PLATFORM, sizeof platform_id, &platform_id, nullptr);
    char platform_name[512] = {0};
    clGetPlatformInfo(platform_id, CL_PLATFORM_NAME, sizeof platform_name - 1, platform_name, nullptr);
    halide_release_cl_context(nullptr);
    halide_device_free(nullptr, &buffer);
    const OpenClDevice &expected = *opencl_pipeline_device();
    EXPECT_EQ(expected.device, name);
    EXPECT_EQ(expected.platform, platform_name);
    EXPECT_EQ(opencl_runs_on_a_cpu(), expected.type == "CPU");
}

}  // namespace
}  // namespace gjp
