#pragma once
// Raw float32 files mapped into memory, for volumes larger than the memory a
// run may use: the slabbed projections (slabs.h) read and write them one
// slab at a time, so that only the slab at hand needs to be resident.
// Little-endian hosts only (the .raw convention, docs/conventions.md).
#include <array>
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>

namespace gjp {
namespace detail {
class UnfinishedFile;
}

// Whether `path` names a .raw file (by extension, any case).
bool is_raw_path(const std::string &path);

// A .raw volume of `shape` (Nx, Ny, Nz), read-only. Throws Error naming the
// file when it is missing, not a regular file, or not exactly the shape's size.
class MappedRawVolume {
public:
    MappedRawVolume(const std::string &path, const std::array<int64_t, 3> &shape);
    ~MappedRawVolume();
    MappedRawVolume(const MappedRawVolume &) = delete;
    MappedRawVolume &operator=(const MappedRawVolume &) = delete;

    const float *data() const { return data_; }
    // Planes z0 .. z0 + nz - 1 are done with: their pages may leave memory.
    void release_planes(int64_t z0, int64_t nz) const;

private:
    std::string path_;
    std::array<int64_t, 3> shape_;
    const float *data_ = nullptr;
    size_t bytes_ = 0;
};

// A .raw output of `floats` values written through a memory map: a temporary
// file beside `path` with every block allocated up front (a full disk is an
// Error before any work), renamed onto `path` by commit(), removed when
// destroyed without one.
class MappedRawOutput {
public:
    MappedRawOutput(const std::string &path, size_t floats);
    ~MappedRawOutput();
    MappedRawOutput(const MappedRawOutput &) = delete;
    MappedRawOutput &operator=(const MappedRawOutput &) = delete;

    float *data() { return data_; }
    // Writes floats [begin, begin + n) back to the file and lets their pages go.
    void flush(size_t begin, size_t n);
    void commit();  // Error (and no file) when the data cannot be written

private:
    void unmap();
    std::string path_;
    std::unique_ptr<detail::UnfinishedFile> tmp_;  // the file mapped, until commit()
    float *data_ = nullptr;
    size_t bytes_ = 0;
};

}  // namespace gjp
