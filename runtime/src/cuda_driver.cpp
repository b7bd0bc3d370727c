#include "gjp/cuda_driver.h"

#include <dlfcn.h>

#include "gjp/error.h"

namespace gjp {

namespace {

std::string probe() {
    // Halide's CUDA runtime dlopens "libcuda.so" only, which driver installs
    // often lack (containers with NVIDIA's toolkit mount libcuda.so.1 alone);
    // its symbol lookup falls back to the process's global symbols, so
    // loading the driver here RTLD_GLOBAL lets the pipelines find it as well.
    void *lib = dlopen("libcuda.so.1", RTLD_NOW | RTLD_GLOBAL);
    if (!lib) {
        const char *first = dlerror();  // the versioned name's reason: what the driver installs
        const std::string why = first ? first : "not found";
        lib = dlopen("libcuda.so", RTLD_NOW | RTLD_GLOBAL);
        if (!lib) return "the NVIDIA driver library cannot be loaded (" + why + ")";
    }
    using Init = int (*)(unsigned);
    using Count = int (*)(int *);
    const auto init = reinterpret_cast<Init>(dlsym(lib, "cuInit"));
    const auto count = reinterpret_cast<Count>(dlsym(lib, "cuDeviceGetCount"));
    if (!init || !count) return "libcuda has no cuInit/cuDeviceGetCount";
    if (const int status = init(0); status != 0)
        return "cuInit failed with CUDA error " + std::to_string(status) +
               (status == 100 ? " (CUDA_ERROR_NO_DEVICE)" : "");
    int n = 0;
    if (count(&n) != 0 || n < 1) return "the driver sees no CUDA device";
    return "";
}

}  // namespace

std::string cuda_unavailable_reason() {
    static const std::string reason = probe();  // once: cuInit is process-wide
    return reason;
}

void require_cuda(const std::string &variant) {
    const std::string why = cuda_unavailable_reason();
    if (!why.empty()) throw Error("no CUDA device: variant " + variant + " needs a CUDA GPU, but " + why);
}

}  // namespace gjp
