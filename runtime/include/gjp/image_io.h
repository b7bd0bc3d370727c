#pragma once
// Volume and projection files, chosen by extension:
//   .raw          float32 little-endian in the order of docs/conventions.md (shape given)
//   .tif / .tiff  float32, one page per z slice or per projection
//   .exr          float32 through OpenImageIO, one subimage per slice/projection
// Writes go to a temporary file beside the target and are renamed into place,
// so an interrupted run never leaves a half-written result.
// Every failure throws gjp::Error naming the file and the problem.
#include <array>
#include <functional>
#include <string>

#include "arrays.h"

namespace gjp {

// `shape` is required for .raw (the file size must match it exactly) and, when
// non-zero, checked against the shape found in a .tif/.exr file.
Volume read_volume(const std::string &path, std::array<int64_t, 3> shape = {0, 0, 0});
void write_volume(const std::string &path, const Volume &volume);
// A .tif or .exr volume of `shape` (Nx, Ny, Nz) written plane by plane:
// plane(z) gives z plane z (Ny x Nx floats, x fastest). The planes are asked
// for in order, twice (to write, then to check what was written); a caller
// may let plane z go once plane z + 1 is asked for, so that the volume can
// come from a memory-mapped file larger than memory.
void write_volume_planes(const std::string &path, const std::array<int64_t, 3> &shape,
                         const std::function<const float *(int64_t z)> &plane);

// A .tif or .exr volume read a run of z planes (pages) at a time, for volumes
// larger than the memory a run may use (a .raw one is memory-mapped instead:
// mapped_file.h). The file's shape is checked against `shape` on opening.
class VolumePages {
public:
    VolumePages(const std::string &path, const std::array<int64_t, 3> &shape);
    // Planes z0 .. z0 + nz - 1 into dst (nz x Ny x Nx floats, x fastest).
    void read(int64_t z0, int64_t nz, float *dst) const;

private:
    std::string path_;
    std::array<int64_t, 3> shape_;
};

// `shape` = {n_angles, rows, cols}; same rules as read_volume.
Projections read_projections(const std::string &path, std::array<int64_t, 3> shape = {0, 0, 0});
void write_projections(const std::string &path, const Projections &projections);

// An 8-bit grey PNG of one image (rows x cols, column fastest), values mapped
// linearly from [lo, hi] (lo == hi: the image's own min and max).
void write_png(const std::string &path, const float *image, int64_t rows, int64_t cols, float lo = 0.0f,
               float hi = 0.0f);

}  // namespace gjp
