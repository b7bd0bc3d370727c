#pragma once
// Helpers shared by the GoogleTest suites: test volumes, small scenes, the
// variants that fit a scene, and message checks.
#include <algorithm>
#include <array>
#include <cctype>
#include <cstdint>
#include <ostream>
#include <random>
#include <string>
#include <vector>

#include "gjp/arrays.h"
#include "gjp/opencl_devices.h"
#include "gjp/registry.h"
#include "gjp/scene_analysis.h"
#include "gjp/scene.h"

namespace gjp {
// gtest prints a variant parameter by its name.
inline void PrintTo(const Variant &v, std::ostream *os) { *os << v.name; }
}  // namespace gjp

namespace gjp::test {

// Uniform [0, 1) values, fixed seed (reproducible across runs and machines).
inline Volume random_volume(std::array<int64_t, 3> shape, uint32_t seed = 12345u) {
    Volume v(shape);
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> dist(0.0f, 1.0f);
    for (float &x : v.data) x = dist(rng);
    return v;
}

// A small anisotropic, off-centre volume: 24 x 20 x 16 voxels of
// 0.9 x 1.1 x 1.3 mm, centred at (1.5, -2.0, 0.7) mm.
inline VolumeGrid small_grid() {
    VolumeGrid g;
    g.shape = {24, 20, 16};
    g.spacing = {0.9, 1.1, 1.3};
    g.offset = {1.5, -2.0, 0.7};
    return g;
}

// 12 views over 360 degrees on a 20-row x 24-column detector.
// Cone: SOD 60 mm, SDD 120 mm, 3.0 x 2.5 mm pixels (some rays leave through
// the top and bottom faces). Parallel: 1.6 x 1.2 mm pixels.
inline Scene small_scene(BeamKind beam) {
    Scene s;
    s.name = beam == BeamKind::cone ? "small-cone" : "small-parallel";
    s.beam = beam;
    s.volume = small_grid();
    s.detector.rows = 20;
    s.detector.cols = 24;
    s.views = beam == BeamKind::cone ? circular_cone_rows(60.0, 120.0, 3.0, 2.5, 12)
                                     : circular_parallel_rows(1.6, 1.2, 12);
    return s;
}

// A named scene keeping only the listed views.
inline Scene subset_of_named(const std::string &name, const std::vector<int> &keep) {
    Scene full = named_scene(name);
    Scene s = full;
    s.views.clear();
    for (int k : keep) s.views.push_back(full.views.at(static_cast<size_t>(k)));
    return s;
}

// The built-in variants of one beam kind.
inline std::vector<Variant> variants_of(BeamKind beam) {
    std::vector<Variant> out;
    for (const Variant &v : builtin_variants())
        if (v.beam == beam) out.push_back(v);
    return out;
}

// Whether a variant's form applies to the scene (a column-shared variant
// refuses scenes whose rows do not step along z or where z drives).
inline bool can_run(const Variant &v, const Scene &s) { return variant_can_run(v, analyse_scene(s)); }

inline bool reference_knows(const std::string &model) {
    return model == "gjp-lin" || model == "gjp-spl";
}

inline std::string lower(std::string s) {
    std::transform(s.begin(), s.end(), s.begin(),
                   [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
    return s;
}

inline bool contains_ci(const std::string &haystack, const std::string &needle) {
    return lower(haystack).find(lower(needle)) != std::string::npos;
}

// gtest-friendly parameter name: letters, digits and '_' only.
inline std::string param_name(const std::string &s) {
    std::string out;
    for (char c : s) out += std::isalnum(static_cast<unsigned char>(c)) ? c : '_';
    return out;
}

}  // namespace gjp::test
