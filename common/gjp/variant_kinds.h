#pragma once
// The kinds that describe a compiled variant, shared by the generators (which
// build one of each), the build's variant table (variants/CMakeLists.txt) and
// the runtime's registry (which looks them up). Code compares these enums;
// their names appear only at the boundaries: the CLI, scene files, metadata
// and printed tables (runtime/include/gjp/registry.h parses them).
#include <array>
#include <cstddef>
#include <optional>
#include <string_view>

namespace gjp {

// The projector model: what a ray integral means (docs/conventions.md).
// voxel_driven is a backprojector only (the unmatched gather of FDK).
enum class Model { gjp_lin, gjp_spl, pencil, pencil_2x2, voxel_driven };
// Where a pipeline runs.
enum class Backend { cpu, opencl, cuda };
// generic runs any scene of its beam kind; column_shared only scenes whose
// detector columns lie in planes containing the pipeline's z axis
// (runtime/include/gjp/scene_analysis.h).
enum class Form { generic, column_shared };
// A projector (volume to projections) or a backprojector (the reverse).
enum class Direction { forward, backward };
// The x86 instruction set a CPU pipeline was compiled for, narrowest first.
enum class Isa { sse41, avx2, avx512 };
// How a pipeline's volume input is stored. The algorithm always reads
// volume(z, y, x); a layout is only the order of the stored dimensions.
enum class VolumeLayout {
    z_fastest,  // argument "volume", buffer (z, y, x): the rotation axis fastest, the paper's layout
    x_fastest,  // argument "volume_x_fastest", buffer (x, y, z): the file layout, no transpose
};

// The names of each kind, in the order of its enumerators: what the CLI
// accepts and prints.
template <typename Kind>
struct KindNames;
template <>
struct KindNames<Model> {
    static constexpr std::string_view what = "projector model";
    static constexpr std::array<std::string_view, 5> names = {"gjp-lin", "gjp-spl", "pencil", "pencil-2x2",
                                                              "voxel-driven"};
};
template <>
struct KindNames<Backend> {
    static constexpr std::string_view what = "backend";
    static constexpr std::array<std::string_view, 3> names = {"cpu", "opencl", "cuda"};
};
template <>
struct KindNames<Form> {
    static constexpr std::string_view what = "form";
    static constexpr std::array<std::string_view, 2> names = {"generic", "column_shared"};
};
template <>
struct KindNames<Direction> {
    static constexpr std::string_view what = "direction";
    static constexpr std::array<std::string_view, 2> names = {"forward", "backward"};
};
template <>
struct KindNames<Isa> {
    static constexpr std::string_view what = "instruction set";
    static constexpr std::array<std::string_view, 3> names = {"sse41", "avx2", "avx512"};
};
template <>
struct KindNames<VolumeLayout> {
    static constexpr std::string_view what = "volume layout";
    static constexpr std::array<std::string_view, 2> names = {"z_fastest", "x_fastest"};
};

template <typename Kind>
constexpr std::string_view name_of(Kind kind) {
    return KindNames<Kind>::names[std::size_t(kind)];
}

// The kind of this name; nullopt for a name that is none of them.
template <typename Kind>
constexpr std::optional<Kind> kind_named(std::string_view name) {
    for (std::size_t i = 0; i < KindNames<Kind>::names.size(); ++i)
        if (KindNames<Kind>::names[i] == name) return Kind(i);
    return std::nullopt;
}

// The name of the pipeline argument that carries the volume in a layout:
// the runtime reads the layout back from the pipeline's metadata.
constexpr const char *volume_input_name(VolumeLayout layout) {
    return layout == VolumeLayout::z_fastest ? "volume" : "volume_x_fastest";
}

}  // namespace gjp
