#pragma once
// Volumes and projection stacks in the file layout of docs/conventions.md.
// The pipelines' own layouts (z-fastest padded volume) are made in forward.cpp.
#include <array>
#include <cstddef>
#include <cstdint>
#include <vector>

namespace gjp {

// Nx x Ny x Nz voxels, x fastest, then y, then z (a stack of z slices).
struct Volume {
    std::array<int64_t, 3> shape{0, 0, 0};  // Nx, Ny, Nz
    std::vector<float> data;

    Volume() = default;
    explicit Volume(std::array<int64_t, 3> s, float fill = 0.0f)
        : shape(s), data(static_cast<size_t>(s[0] * s[1] * s[2]), fill) {}
    int64_t voxels() const { return shape[0] * shape[1] * shape[2]; }
    float &at(int64_t ix, int64_t iy, int64_t iz) {
        return data[static_cast<size_t>((iz * shape[1] + iy) * shape[0] + ix)];
    }
    float at(int64_t ix, int64_t iy, int64_t iz) const {
        return data[static_cast<size_t>((iz * shape[1] + iy) * shape[0] + ix)];
    }
};

// n_angles images of rows x cols, column fastest, then row, then projection.
struct Projections {
    int64_t n_angles = 0, rows = 0, cols = 0;
    std::vector<float> data;

    Projections() = default;
    Projections(int64_t n, int64_t r, int64_t c, float fill = 0.0f)
        : n_angles(n), rows(r), cols(c), data(static_cast<size_t>(n * r * c), fill) {}
    float &at(int64_t angle, int64_t row, int64_t col) {
        return data[static_cast<size_t>((angle * rows + row) * cols + col)];
    }
    float at(int64_t angle, int64_t row, int64_t col) const {
        return data[static_cast<size_t>((angle * rows + row) * cols + col)];
    }
};

}  // namespace gjp
