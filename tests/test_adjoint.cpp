// The matched backprojectors are the transposes of their forward projectors
// (gjp-lin, gjp-spl, pencil, pencil-2x2).
//
// 1. The adjoint identity <A x, y> = <x, A^T y> (dot products accumulated in
//    double) for every matched pair, on random volumes and projections, random
//    cone_vec / parallel3d_vec geometries, circular scans and the stiff cases
//    of test_stiff.cpp (stiff_cases.h), both backends.
// 2. A^T against an independent double-precision transpose: column v of A is
//    the reference projection (tests/reference: Algorithm 1 for gjp-*,
//    Siddon for pencil*) of the unit volume e_v, so
//    (A^T y)_v = <reference_forward(e_v), y> for every voxel v.
// 3. Bad input: clear errors.
#include <omp.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <random>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "algorithm1.h"
#include "gjp/backward.h"
#include "gjp/error.h"
#include "gjp/forward.h"
#include "siddon.h"
#include "stiff_cases.h"
#include "test_util.h"

namespace {

using namespace gjp;
using namespace test::stiff;

using test::random_projections;

template <typename A, typename B>
double dot(const std::vector<A> &a, const std::vector<B> &b) {
    double s = 0.0;
    for (size_t k = 0; k < a.size(); k++) s += double(a[k]) * double(b[k]);
    return s;
}

// The backprojectors that have a forward twin: model, beam and backend alike.
std::vector<Variant> matched_backprojectors() {
    std::vector<Variant> out;
    for (const Variant &b : builtin_variants(Direction::backward))
        for (const Variant &f : builtin_variants())
            if (f.model == b.model && f.beam == b.beam && f.backend == b.backend && f.form == Form::generic) {
                out.push_back(b);
                break;
            }
    return out;
}

void expect_refusal(const Scene &scene, const Variant &back) {
    try {
        backward(random_projections(scene, 1u), scene, back);
        ADD_FAILURE() << back.name << " ran a scene outside its form's conditions";
    } catch (const Error &e) {
        EXPECT_NE(std::string(e.what()).find("cannot run this scene"), std::string::npos) << e.what();
    }
}

// A circular scan of 3 views on grid whose top and bottom rays leave through
// the z faces: the scenes the column-shared form runs.
Scene circular_scene(BeamKind beam, const VolumeGrid &grid, int n_views) {
    Scene s;
    s.beam = beam;
    s.volume = grid;
    s.detector.rows = 12;
    s.detector.cols = 14;
    s.views = beam == BeamKind::cone ? circular_cone_rows(40.0, 80.0, 1.6, 3.0, n_views, 250.0)
                                     : circular_parallel_rows(0.8, 1.5, n_views, 250.0);
    return s;
}

class Adjoint : public ::testing::TestWithParam<Variant> {
protected:
    void SetUp() override {
        if (GetParam().backend == Backend::opencl && !opencl_available()) GTEST_SKIP() << "no OpenCL device";
    }
    // <A x, y> against <x, A^T y> for the forward variant `forward_variant`
    // (default: the generic one) on one scene.
    void check(const Scene &scene, const std::string &what, uint32_t seed, const Variant *forward_variant = nullptr) {
        const Variant &back = GetParam();
        const Variant &fwd = forward_variant ? *forward_variant : find_variant({back.model, back.beam, back.backend});
        SCOPED_TRACE(what + ", " + fwd.name + " / " + back.name);
        if (!test::can_run(back, scene)) {
            // A specialised form refuses, by name, a scene outside its conditions.
            expect_refusal(scene, back);
            return;
        }
        const Volume x = test::random_volume(scene.volume.shape, seed);
        const Projections y = random_projections(scene, seed + 1);
        const Projections ax = forward(x, scene, fwd);
        const Volume aty = backward(y, scene, back);
        ASSERT_EQ(aty.shape, scene.volume.shape);
        const double lhs = dot(ax.data, y.data), rhs = dot(x.data, aty.data);
        // Both sides are sums of nonnegative terms here (x, y, weights >= 0),
        // so each is its own scale; a scene that misses gives exactly 0 twice.
        if (lhs == 0.0) {
            EXPECT_EQ(rhs, 0.0);
            return;
        }
        EXPECT_LE(std::abs(lhs - rhs), 1e-5 * std::abs(lhs)) << "<Ax, y> = " << lhs << ", <x, A^T y> = " << rhs;
    }
};

TEST_P(Adjoint, RandomVecGeometries) {
    for (uint32_t seed : {3u, 5u}) {
        check(random_scene(GetParam().beam, test::small_grid(), 5, seed), "random scene", seed);
        check(random_scene(GetParam().beam, inexact_grid(), 4, seed + 10, 9, 11, 1.2), "random near scene", seed);
    }
}

TEST_P(Adjoint, CircularScanBothForms) {
    const Scene scene = test::small_scene(GetParam().beam);
    check(scene, "small circular scene", 7u);
    // The specialised forward forms are the same operator.
    const Variant &picked = find_variant({GetParam().model, scene, GetParam().backend});
    check(scene, "small circular scene, picked form", 9u, &picked);
}

TEST_P(Adjoint, S16) {
    const Scene scene =
        test::subset_of_named(GetParam().beam == BeamKind::cone ? "S16" : "P16", {0, 29, 45, 90, 137, 271});
    check(scene, "S16, 6 views", 11u);
}

TEST_P(Adjoint, StiffCases) {
    uint32_t seed = 100;
    for (const NamedScene &s : stiff_scenes(GetParam().beam)) check(s.scene, s.name, seed++);
}

INSTANTIATE_TEST_SUITE_P(Builtin, Adjoint, ::testing::ValuesIn(matched_backprojectors()),
                         [](const ::testing::TestParamInfo<Variant> &info) { return info.param.name; });

// ---- A^T column by column against the double-precision reference ----------

class AgainstReferenceTranspose : public ::testing::TestWithParam<Variant> {};

// (A^T y)_v for every voxel v from the reference, cached per model and scene
// so that both backends are checked against one computation.
const std::vector<double> &reference_transpose(const Scene &scene, Model model, const std::string &key,
                                               const Projections &y) {
    static std::map<std::string, std::vector<double>> cache;
    auto it = cache.find(key);
    if (it != cache.end()) return it->second;
    // One thread: thousands of tiny reference runs, whose OpenMP start-up
    // would dominate (and spin) on a loaded machine.
    const int threads = omp_get_max_threads();
    omp_set_num_threads(1);
    Volume unit(scene.volume.shape, 0.0f);
    std::vector<double> want(size_t(unit.voxels()));
    for (size_t v = 0; v < want.size(); v++) {
        unit.data[v] = 1.0f;
        want[v] = dot(reference::reference_forward_any(unit, scene, model).data, y.data);
        unit.data[v] = 0.0f;
    }
    omp_set_num_threads(threads);
    return cache.emplace(key, std::move(want)).first->second;
}

TEST_P(AgainstReferenceTranspose, EveryVoxel) {
    const Variant &back = GetParam();
    if (back.backend == Backend::opencl && !opencl_available()) GTEST_SKIP() << "no OpenCL device";
    if (!reference::knows_model(back.model)) GTEST_SKIP() << "no reference for " << back.model;
    const VolumeGrid grid = dyadic_grid();  // 12 x 10 x 8
    // (One view, as a SART update backprojects: the CPU schedule's second
    // share of the views is then empty and left out of the sum.)
    std::vector<std::pair<std::string, Scene>> scenes{{"random", random_scene(back.beam, grid, 3, 83u, 5, 6)},
                                                      {"one view", random_scene(back.beam, grid, 1, 97u, 5, 6)},
                                                      {"circular", circular_scene(back.beam, grid, 3)},
                                                      {"circular, one view", circular_scene(back.beam, grid, 1)}};
    // Rays along the axes on voxel centres and faces, and ties of the driving
    // axis: GJP's weights at their special values. (Not for the pencil beams:
    // on a cell face, which cell a length goes to is the tie rule's choice,
    // and the pencil models and Siddon's reference choose differently.)
    if ((back.model == Model::gjp_lin || back.model == Model::gjp_spl)) {
        std::vector<AxisRay> rays = axis_rays(grid);
        rays.resize(40);
        scenes.push_back({"axis rays", ray_scene(back.beam, grid, axis_grid_rays(grid, rays))});
        scenes.push_back({"ties", ray_scene(back.beam, grid, tie_grid_rays(grid))});
    }
    // (A specialised form: the scenes it runs; Adjoint checks it refuses the others.)
    if (back.form != Form::generic) {
        scenes.erase(
            std::remove_if(scenes.begin(), scenes.end(), [&](const auto &s) { return !test::can_run(back, s.second); }),
            scenes.end());
        const auto circular = std::count_if(scenes.begin(), scenes.end(),
                                            [](const auto &s) { return s.first.rfind("circular", 0) == 0; });
        ASSERT_EQ(circular, 2) << "the circular scenes are outside the " << back.form << " form's conditions";
    }
    // The pencil models' float32 lengths meet Siddon's to 1e-4 per ray
    // (test_pencil.cpp): their columns of A can do no better than that.
    const double tolerance = (back.model == Model::gjp_lin || back.model == Model::gjp_spl) ? 1e-5 : 1e-4;
    for (const auto &[name, scene] : scenes) {
        const Projections y = random_projections(scene, 89u);
        const Volume got = backward(y, scene, back);
        const std::vector<double> &want =
            reference_transpose(scene, back.model, to_string(back.model) + " " + to_string(back.beam) + " " + name, y);
        double largest = 0.0;
        for (double w : want) largest = std::max(largest, std::abs(w));
        ASSERT_GT(largest, 0.0) << "test geometry: the rays miss the volume";
        int off = 0;
        for (size_t v = 0; v < want.size(); v++)
            if (!(std::abs(double(got.data[v]) - want[v]) <= tolerance * largest) && off++ < 10)
                ADD_FAILURE() << back.name << ", " << name << ": voxel " << v << " got " << got.data[v]
                              << ", the reference transpose gives " << want[v];
        EXPECT_EQ(off, 0) << name;
    }
}

INSTANTIATE_TEST_SUITE_P(Builtin, AgainstReferenceTranspose, ::testing::ValuesIn(matched_backprojectors()),
                         [](const ::testing::TestParamInfo<Variant> &info) { return info.param.name; });

// ---- registry and bad input -------------------------------------------------

TEST(BackwardRegistry, EveryForwardVariantHasItsTranspose) {
    for (const Variant &f : builtin_variants()) {
        if (f.form != Form::generic) continue;
        const Variant &b = find_variant({f.model, f.beam, f.backend, Direction::backward});
        EXPECT_EQ(b.direction, Direction::backward);
        EXPECT_EQ(b.model, f.model);
        EXPECT_EQ(b.beam, f.beam);
        EXPECT_EQ(b.backend, f.backend);
    }
}

template <typename F>
void expect_error(F &&f, const std::string &needle) {
    try {
        f();
        ADD_FAILURE() << "no error; expected one mentioning '" << needle << "'";
    } catch (const Error &e) {
        EXPECT_TRUE(test::contains_ci(e.what(), needle)) << e.what();
    }
}

TEST(BackwardBadInput, ClearErrors) {
    const Scene cone = test::small_scene(BeamKind::cone);
    const Variant &back = find_variant({Model::gjp_lin, BeamKind::cone, Backend::cpu, Direction::backward});
    VariantQuery no_such_isa{Model::pencil, BeamKind::cone, Backend::cpu, Direction::backward};
    no_such_isa.isa = Isa::avx512;  // the pencil models are built for AVX2 only
    expect_error([&] { find_variant(no_such_isa); }, "no compiled backprojector");
    expect_error(
        [&] { backward(Projections(cone.n_angles(), cone.detector.rows + 1, cone.detector.cols), cone, back); },
        "do not match");
    Projections short_data = random_projections(cone, 1u);
    short_data.data.pop_back();
    expect_error([&] { backward(short_data, cone, back); }, "values");
    const Scene parallel = test::small_scene(BeamKind::parallel);
    expect_error([&] { backward(random_projections(parallel, 1u), parallel, back); }, "geometry");
    expect_error(
        [&] {
            check_backprojector_fits(find_variant({Model::gjp_lin, BeamKind::cone}), cone);
        },
        "not a backprojector");
    expect_error([&] { check_variant_fits(back, cone); }, "not a forward");
    Scene huge = cone;
    huge.volume.shape = {2048, 2048, 1024};
    expect_error([&] { check_backprojector_fits(back, huge); }, "too large");
    Scene nan_scene = cone;
    nan_scene.views[0][0] = std::nan("");
    expect_error([&] { backward(random_projections(cone, 1u), nan_scene, back); }, "");
}

}  // namespace
