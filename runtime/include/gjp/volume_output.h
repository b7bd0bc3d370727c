#pragma once
// A volume output larger than the memory a run may use, in any of gjp's
// volume formats, written slab by slab (backprojections and FDK in z-slabs,
// SIRT past memory).
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

namespace gjp {

class MappedRawOutput;

// A .raw output is the memory map itself (MappedRawOutput). A .tif or .exr
// output is first a memory-mapped scratch .raw beside it (disk space for the
// float32 volume, reserved up front), written into the image file plane by
// plane by commit(), which then removes it. Either way only the slab at hand
// needs to be resident. Without commit() nothing is left behind.
class SlabbedVolumeOutput {
public:
    SlabbedVolumeOutput(const std::string &path, const std::array<int64_t, 3> &shape);
    ~SlabbedVolumeOutput();
    SlabbedVolumeOutput(const SlabbedVolumeOutput &) = delete;
    SlabbedVolumeOutput &operator=(const SlabbedVolumeOutput &) = delete;

    float *data();  // the whole volume, file layout (x fastest)
    // Floats [begin, begin + n) are final: written back, their pages let go.
    void flush(size_t begin, size_t n);
    void commit();  // Error (and no file) when the volume cannot be written
    // Where the volume lies until commit(): the output, or the scratch file.
    bool through_scratch() const { return scratch_; }

private:
    std::string path_;
    std::array<int64_t, 3> shape_;
    std::unique_ptr<MappedRawOutput> map_;
    bool scratch_ = false;
};

}  // namespace gjp
