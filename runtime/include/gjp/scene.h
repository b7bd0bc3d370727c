#pragma once
// Scenes: geometry (ASTRA-style vector rows in mm), volume grid and detector,
// with the conventions of docs/conventions.md.
#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace gjp {

enum class BeamKind { cone, parallel };
const char *to_string(BeamKind beam);                        // "cone_vec" / "parallel3d_vec"
BeamKind parse_beam_kind(const std::string &geometry_type);  // throws Error

struct VolumeGrid {
    std::array<int64_t, 3> shape{0, 0, 0};         // Nx, Ny, Nz voxels
    std::array<double, 3> spacing{1.0, 1.0, 1.0};  // mm
    std::array<double, 3> offset{0.0, 0.0, 0.0};   // mm, centre of the grid
    int64_t voxels() const { return shape[0] * shape[1] * shape[2]; }
    // World position (mm) of voxel (ix, iy, iz)'s centre.
    std::array<double, 3> voxel_centre(double ix, double iy, double iz) const;
    // World point (mm) to grid coordinates (voxel centres at integers).
    std::array<double, 3> to_grid(const std::array<double, 3> &world_mm) const;
};

struct Detector {
    int64_t rows = 0, cols = 0;
};

// One projection: cone_vec  srcX srcY srcZ  dX dY dZ  uX uY uZ  vX vY vZ,
//             parallel3d_vec rayX rayY rayZ dX dY dZ  uX uY uZ  vX vY vZ.
using GeometryRow = std::array<double, 12>;

struct Scene {
    std::string name;  // "S128", a file name, ...
    BeamKind beam = BeamKind::cone;
    VolumeGrid volume;
    Detector detector;
    std::vector<GeometryRow> views;
    // Where the voxel-driven backprojector's cone-beam weight is 1 (FDK's
    // isocentre, mm); unset: the volume grid's centre. A slab of a volume
    // (slabs.h) keeps the whole volume's, so that its weights do not change.
    std::optional<std::array<double, 3>> weight_centre;
    int64_t n_angles() const { return static_cast<int64_t>(views.size()); }
    // Centre (mm) of pixel (row, col) of projection `angle`.
    std::array<double, 3> pixel_centre(int64_t angle, double row, double col) const;
};

// ASTRA's circular `cone` converted to vectors (docs/conventions.md), angles
// t_k = k * arc / n_angles, k = 0 .. n_angles - 1.
std::vector<GeometryRow> circular_cone_rows(double sod, double sdd, double du, double dv, int64_t n_angles,
                                            double arc_degrees = 360.0);
// Parallel beam about z in the cone's frame: ray (-sin t, cos t, 0) (source
// side to detector side), d = 0, u = (cos t du, sin t du, 0), v = (0, 0, dv).
std::vector<GeometryRow> circular_parallel_rows(double du, double dv, int64_t n_angles, double arc_degrees = 360.0);

// The benchmark scenes of docs/conventions.md: "S<N>" (cone, N^3 volume of 1 mm voxels,
// N x N detector, 10 degree cone, 360 projections) and its parallel-beam twin
// "P<N>" (N x N detector of 1 mm pixels). Throws Error for other names.
Scene named_scene(const std::string &name);
bool is_scene_name(const std::string &name);

// Reads a geometry file: one projection per line, 12 numbers (blank lines
// and lines starting with '#' are skipped). Throws Error naming file and line.
std::vector<GeometryRow> read_geometry_file(const std::string &path);
std::vector<GeometryRow> parse_geometry_text(const std::string &text, const std::string &source);

// Checks the scene for NaN/Inf, non-positive shapes and spacings, zero-length
// u or v, a detector plane through the source, ... Throws Error naming it.
void validate_scene(const Scene &scene);

// The pipelines' axes, named by world axes: pipeline axis k (the pipelines'
// x, y, z) is world axis world[k]. The pipelines keep their z fastest in
// memory, and their column-shared form needs the detector rows to step along
// z, so the runtime relabels the axes of the scenes it hands them
// (scene_analysis.h: pipeline_axes). Only a relabelling: line integrals do
// not change.
struct AxisOrder {
    std::array<int, 3> world{0, 1, 2};
    bool is_identity() const { return world[0] == 0 && world[1] == 1 && world[2] == 2; }
    bool operator==(const AxisOrder &o) const { return world == o.world; }
    // A triple along the world axes, along the pipelines' instead (and back).
    template <typename T>
    std::array<T, 3> to_pipeline(const std::array<T, 3> &w) const {
        return {w[size_t(world[0])], w[size_t(world[1])], w[size_t(world[2])]};
    }
    template <typename T>
    std::array<T, 3> to_world(const std::array<T, 3> &p) const {
        std::array<T, 3> w{};
        for (size_t k = 0; k < 3; k++) w[size_t(world[k])] = p[k];
        return w;
    }
};
// The scene with its volume grid and geometry rows in the axes of `order`.
Scene relabel_axes(const Scene &scene, const AxisOrder &order);
// "x, y, z" for the identity, "z, x, y" where pipeline x is world z, ...
std::string to_string(const AxisOrder &order);

// The pipelines' geometry input: per projection, the ray family of
// common/gjp/ray_family.h in grid units, computed in double and rounded once,
// in the scene's axes as they are (relabel them first: relabel_axes).
std::vector<float> pipeline_geometry(const Scene &scene);
int pipeline_geometry_row_size();

}  // namespace gjp
