#pragma once
// Whether the NVIDIA driver can run the CUDA variants here (the GPU kit,
// docs/gpu.md): probed through the driver library itself, loaded at run time,
// so that gjp neither links nor needs CUDA where there is no GPU.
#include <string>

namespace gjp {

// "" when libcuda loads and cuInit finds a device; else why not, in words.
std::string cuda_unavailable_reason();
// Throws Error("no CUDA device: ...") naming `variant` and the reason.
void require_cuda(const std::string &variant);

}  // namespace gjp
