// Scans about any axis, and cones of any width, in the column-shared form.
//
// 1. Axis relabelling (scene.h: pipeline_axes). The runtime hands the
//    pipelines every scene with the axis its detector rows step along as
//    their z. A scan about x or y is built here as the small anisotropic,
//    off-centre scan about z with its world axes rotated (volume grid, volume
//    and geometry alike), so the same line integrals must come out; each is
//    checked against the double-precision reference of Algorithm 1, which
//    knows nothing of the relabelling, and the generic variant run in the
//    relabelled axes against itself run in the world's (<= 1e-6: the same
//    sums, the same float geometry up to the order of its coordinates).
//    Backprojection in the relabelled axes passes the adjoint identity with
//    its forward twin, and the reconstruction methods' native voxel order
//    round-trips.
// 2. The generic variants of scenes where z never drives (driving_axes=xy,
//    each z pair of voxels read at once): tilted detectors of scans about z
//    and about y against the reference, the runtime's pick for them, and
//    their refusal of scenes where z drives; with the column-shared gather,
//    a NaN voxel just above integer-z samples, which must stay out of them.
// 3. Blocks of sampling planes (column_shared_blocks.h): every built-in
//    column-shared variant this CPU runs (blocks of 8 and 4, and the gather
//    per row) against the reference on full cones of 10, 16 and 30 degrees,
//    or its refusal past its block's limit; the runtime's pick admits the
//    scene and is the first of its ISA's list that does.
#include <algorithm>
#include <cmath>
#include <functional>
#include <iostream>
#include <limits>
#include <map>
#include <random>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "algorithm1.h"
#include "gjp/backward.h"
#include "gjp/column_shared_blocks.h"
#include "gjp/error.h"
#include "gjp/forward.h"
#include "gjp/reconstruction.h"
#include "gjp/scene_analysis.h"
#include "siddon.h"
#include "test_util.h"

namespace {

using namespace gjp;
using test::rel_l2;

// The tolerance of test_against_reference.cpp, which explains it.
constexpr double kTolerance = 1e-5;

using test::rotate_axes;

// The small anisotropic, off-centre cone scan about z (test_util.h), at views
// away from multiples of 45 degrees, with the detector off-centre by a
// fraction of a pixel along its columns and its rows (as RTK's detector
// offsets place it): the central ray then leaves the plane z = 0, and the
// rows of a column must still share their in-plane line exactly.
Scene scan_about_z(BeamKind beam) {
    Scene s = test::small_scene(beam);
    std::vector<GeometryRow> views;
    for (size_t k : {1u, 4u, 7u, 10u}) views.push_back(s.views[k]);
    for (GeometryRow &g : views)
        for (int k = 0; k < 3; k++) g[size_t(3 + k)] += 0.37 * g[size_t(6 + k)] + 0.61 * g[size_t(9 + k)];
    s.views = views;
    return s;
}

struct AxisCase {
    int shift;  // 1: about x, 2: about y
    BeamKind beam;
};

class AboutAnyAxis : public ::testing::TestWithParam<AxisCase> {};

TEST_P(AboutAnyAxis, PipelineAxesPutTheRowsAlongZ) {
    const Scene s = rotate_axes(scan_about_z(GetParam().beam), GetParam().shift);
    const AxisOrder order = pipeline_axes(s);
    // The rows stepped along z before the rotation, so along x (shift 1) or
    // y (shift 2) now; the other two keep their world order.
    EXPECT_EQ(order.world[2], (2 + GetParam().shift) % 3);
    EXPECT_LT(order.world[0], order.world[1]);
    const Scene relabelled = relabel_axes(s, order);
    EXPECT_TRUE(pipeline_axes(relabelled).is_identity()) << "relabelling twice must change nothing";
    for (int k = 0; k < 3; k++) {
        EXPECT_EQ(relabelled.volume.shape[size_t(k)], s.volume.shape[size_t(order.world[size_t(k)])]);
        EXPECT_EQ(relabelled.volume.spacing[size_t(k)], s.volume.spacing[size_t(order.world[size_t(k)])]);
    }
    EXPECT_TRUE(pipeline_axes(scan_about_z(GetParam().beam)).is_identity());
}

TEST_P(AboutAnyAxis, ColumnSharedFormRunsAndMatchesTheReference) {
    const Scene about_z = scan_about_z(GetParam().beam);
    const Scene s = rotate_axes(about_z, GetParam().shift);
    const Volume volume = rotate_axes(test::random_volume(about_z.volume.shape, 777u), GetParam().shift);
    const SceneTraits traits = analyse_scene(s);
    ASSERT_TRUE(traits.columns_share_in_plane_line) << "the rotated scan must keep the column-shared form";
    EXPECT_FALSE(traits.drives[2]);
    for (const Model model : {Model::gjp_lin, Model::gjp_spl}) {
        const Projections ref = reference::reference_forward_any(volume, s, model);
        const Variant &v = find_variant({model, s});
        EXPECT_EQ(v.form, Form::column_shared) << model;
        const Projections out = forward(volume, s, v);
        std::cout << "[   info   ] " << v.name << " on " << s.name << ": rel_l2 " << rel_l2(ref, out) << "\n";
        EXPECT_LE(rel_l2(ref, out), kTolerance) << v.name << " on " << s.name;
        // The generic variant too, in both axis orders.
        const Variant &generic = find_variant({model, s.beam});
        ForwardProjector world_axes(generic, s, volume, AxisOrder{});
        world_axes.run();
        const Projections g_world = world_axes.result();
        const Projections g_pipeline = forward(volume, s, generic);
        EXPECT_LE(rel_l2(ref, g_world), kTolerance) << generic.name << " in world axes";
        EXPECT_LE(rel_l2(g_world, g_pipeline), 1e-6) << generic.name << ": relabelled against world axes";
    }
}

TEST_P(AboutAnyAxis, BackprojectionIsTheTransposeInRelabelledAxes) {
    const Scene s = rotate_axes(scan_about_z(GetParam().beam), GetParam().shift);
    const Volume x = test::random_volume(s.volume.shape, 4242u);
    Projections y(s.n_angles(), s.detector.rows, s.detector.cols);
    std::mt19937 rng(99u);
    std::uniform_real_distribution<float> dist(0.0f, 1.0f);
    for (float &e : y.data) e = dist(rng);
    for (const Model model : {Model::gjp_lin, Model::gjp_spl}) {
        const Variant &f = find_variant({model, s});
        const Variant &b = find_variant({model, s, Backend::cpu, Direction::backward});
        EXPECT_EQ(b.form, Form::column_shared) << model;
        const Projections ax = forward(x, s, f);
        const Volume aty = backward(y, s, b);
        ASSERT_EQ(aty.shape, x.shape);
        double lhs = 0.0, rhs = 0.0;
        for (size_t k = 0; k < y.data.size(); k++) lhs += double(ax.data[k]) * y.data[k];
        for (size_t k = 0; k < x.data.size(); k++) rhs += double(x.data[k]) * aty.data[k];
        EXPECT_NEAR(lhs, rhs, 1e-5 * std::abs(lhs)) << f.name << " / " << b.name << " on " << s.name;
        // The transposes of the generic pair in world axes give the same volume.
        const Variant &generic_back = find_variant({model, s.beam, Backend::cpu, Direction::backward});
        BackProjector world_axes(generic_back, s, y, AxisOrder{});
        world_axes.run();
        const Volume g = world_axes.result();
        double num = 0.0, den = 0.0;
        for (size_t k = 0; k < g.data.size(); k++) {
            num += (double(g.data[k]) - aty.data[k]) * (double(g.data[k]) - aty.data[k]);
            den += double(g.data[k]) * g.data[k];
        }
        EXPECT_LE(std::sqrt(num / den), kTolerance) << b.name << " against " << generic_back.name << " in world axes";
    }
}

TEST_P(AboutAnyAxis, NativeVoxelOrderRoundTrips) {
    const Scene s = rotate_axes(scan_about_z(GetParam().beam), GetParam().shift);
    const Volume x = test::random_volume(s.volume.shape, 31u);
    const ProjectorPair pair(s, find_variant({Model::gjp_lin, s}),
                             find_variant({Model::gjp_lin, s, Backend::cpu, Direction::backward}));
    const std::vector<float> native = pair.layout().from_volume(x);
    EXPECT_EQ(pair.layout().to_volume(native.data()).data, x.data);
    ViewSubset views{0, 2};
    Projections p(2, s.detector.rows, s.detector.cols);
    pair.forward(native.data(), views, p.data.data());
    EXPECT_EQ(p.data, pair.forward(x, views).data);
}

INSTANTIATE_TEST_SUITE_P(Scans, AboutAnyAxis,
                         ::testing::Values(AxisCase{1, BeamKind::cone}, AxisCase{2, BeamKind::cone},
                                           AxisCase{1, BeamKind::parallel}, AxisCase{2, BeamKind::parallel}),
                         [](const ::testing::TestParamInfo<AxisCase> &info) {
                             return std::string(info.param.shift == 1 ? "AboutX" : "AboutY") +
                                    (info.param.beam == BeamKind::cone ? "Cone" : "Parallel");
                         });

// ---- blocks of sampling planes ------------------------------------------

// S64's volume and detector under a full cone of `degrees` (the conventions'
// construction of S<N> with 5 degrees replaced by degrees / 2), 4 views away
// from multiples of 45 degrees.
Scene cone_of(double degrees) {
    const double half = 0.5 * degrees * M_PI / 180.0, n = 64.0;
    const double sod = (n / 2.0) / std::sin(half), sdd = 2.0 * sod, pixel = 2.0 * sdd * std::tan(half) / n;
    Scene s = named_scene("S64");
    const std::vector<GeometryRow> all = circular_cone_rows(sod, sdd, pixel, pixel, 360);
    s.views = {all[5], all[50], all[95], all[140]};
    s.name = "S64 under a " + std::to_string(int(degrees)) + " degree cone";
    return s;
}

// The z increment per plane of a full cone of 2t about z is at most
// tan(t) / cos(45 deg + the fan's half angle) (a view 45 degrees off the axes);
// blocks of B planes admit it while (B - 1) times it stays under 0.99.
struct BlockCase {
    double cone_degrees;
    int admitted;  // the built-in blocks of at least this many planes that admit it ...
    int refused;   // ... and those of this many or more that do not (9: none)
};

class PlaneBlocks : public ::testing::TestWithParam<BlockCase> {};

TEST_P(PlaneBlocks, EachBlockMatchesTheReference) {
    const Scene s = cone_of(GetParam().cone_degrees);
    const SceneTraits traits = analyse_scene(s);
    ASSERT_TRUE(traits.columns_share_in_plane_line);
    EXPECT_GE(largest_plane_block(traits), GetParam().admitted) << s.name;
    EXPECT_LT(largest_plane_block(traits), GetParam().refused) << s.name;
    const Volume volume = test::random_volume(s.volume.shape, 2024u);
    for (const Model model : {Model::gjp_lin, Model::gjp_spl}) {
        const Variant &picked = find_variant({model, s});
        EXPECT_EQ(picked.form, Form::column_shared) << model << " on " << s.name;
        EXPECT_TRUE(variant_can_run(picked, traits)) << picked.name;
        const Projections ref = reference::reference_forward_any(volume, s, model);
        int checked = 0;
        for (const Variant &v : builtin_variants()) {
            if (v.model != model || v.beam != s.beam || v.backend != Backend::cpu || v.form != Form::column_shared)
                continue;
            if (v.isa == picked.isa && checked == 0 && variant_can_run(v, traits)) {
                EXPECT_EQ(v.name, picked.name) << "the pick is the first of its ISA's list that admits the scene";
            }
            if (!variant_can_run(v, traits)) {
                EXPECT_GE(v.plane_block, GetParam().refused) << v.name;
                try {
                    forward(volume, s, v);
                    ADD_FAILURE() << v.name << " ran a scene past its block's z increment";
                } catch (const Error &e) {
                    EXPECT_NE(std::string(e.what()).find("z moves up to"), std::string::npos) << e.what();
                }
                continue;
            }
            if (v.isa == picked.isa) checked++;
            const Projections out = forward(volume, s, v);
            std::cout << "[   info   ] " << v.name << " (block " << v.plane_block << ") on " << s.name << ": rel_l2 "
                      << rel_l2(ref, out) << "\n";
            EXPECT_LE(rel_l2(ref, out), kTolerance) << v.name << " on " << s.name;
        }
        EXPECT_GE(checked, 1) << model << " on " << s.name;
    }
}

INSTANTIATE_TEST_SUITE_P(Cones, PlaneBlocks,
                         // 10 degrees: 0.087 / cos(50) = 0.14 (7 x 0.14 < 0.99, all blocks);
                         // 16: 0.14 / cos(53) = 0.23 (3 x 0.23 < 0.99 < 7 x 0.23);
                         // 30: 0.27 / cos(60) = 0.54 (0.99 < 3 x 0.54: the gather only).
                         ::testing::Values(BlockCase{10.0, 8, 9}, BlockCase{16.0, 4, 8}, BlockCase{30.0, 2, 4}),
                         [](const ::testing::TestParamInfo<BlockCase> &info) {
                             return "FullCone" + std::to_string(int(info.param.cone_degrees)) + "Degrees";
                         });

TEST(PlaneBlocks, AvxIsasCarryBlocksOfEightAndFourAndTheGather) {
    std::map<Isa, std::set<int>> blocks;
    for (const Variant &v : compiled_variants())
        if (v.form == Form::column_shared && v.direction == Direction::forward && v.beam == BeamKind::cone &&
            v.model == Model::gjp_lin)
            blocks[v.isa].insert(v.plane_block);
    for (const Isa isa : {Isa::avx2, Isa::avx512}) EXPECT_EQ(blocks[isa], (std::set<int>{0, 4, 8})) << isa;
    EXPECT_EQ(blocks[Isa::sse41], (std::set<int>{0}));  // the portable floor: the gather only
}

}  // namespace

// ---- the gather's z windows -----------------------------------------------

// The gather form's rows read their z neighbours from a window of the plane's
// line where a vector's rows all lie in it, and by a gather instruction
// elsewhere (schedules/gather_instructions.h): rows about a voxel and an
// eighth of a voxel apart (the window), eight voxels apart (the gather), and a
// volume whose line is shorter than a window (the gather), each against the
// reference; and their transposes, whose rows add into the line in windows
// where the rows' floors rise (about a voxel apart) and lane by lane elsewhere.
struct RowSpacing {
    const char *name, *tag;
    int64_t n, rows;
};

class GatherRowSpacing : public ::testing::TestWithParam<RowSpacing> {};

namespace {

// The column-shared gather variants (a gather per row and plane), and the
// generic variants that leave z out (each z pair read at once).
bool is_column_shared_gather(const Variant &v) {
    return v.form == Form::column_shared && v.plane_block == 0;
}
bool is_generic_without_z(const Variant &v) {
    return v.form == Form::generic && !v.may_drive[2];
}

// Every built-in variant of the scene's beam that `take` admits, both GJP
// models, against the double reference (at least one variant each).
void expect_variants_match_the_reference(const Volume &volume, const Scene &s,
                                         const std::function<bool(const Variant &)> &take) {
    for (const Model model : {Model::gjp_lin, Model::gjp_spl}) {
        const Projections ref = reference::reference_forward_any(volume, s, model);
        int checked = 0;
        for (const Variant &v : builtin_variants()) {
            if (v.model != model || v.beam != s.beam || !take(v)) continue;
            EXPECT_LE(rel_l2(ref, forward(volume, s, v)), kTolerance) << v.name << " on " << s.name;
            checked++;
        }
        EXPECT_GE(checked, 1) << "no variant of " << model << " of that kind for " << s.name;
    }
}

// The column-shared gather variants against the reference.
void expect_gathers_match_the_reference(const Volume &volume, const Scene &s) {
    expect_variants_match_the_reference(volume, s, is_column_shared_gather);
}

// Every built-in column-shared transpose the scene admits against the generic
// transpose, on random projections: the rows' adds into the z line come in
// windows of sixteen where they rise from row to row, and lane by lane where
// they do not (schedules/line_scatter.h).
void expect_transposes_match_the_generic_one(const Scene &s) {
    Projections y(s.n_angles(), s.detector.rows, s.detector.cols);
    std::mt19937 rng(7u);
    std::uniform_real_distribution<float> dist(0.0f, 1.0f);
    for (float &e : y.data) e = dist(rng);
    for (const Model model : {Model::gjp_lin, Model::gjp_spl}) {
        const Volume generic = backward(y, s, find_variant({model, s.beam, Backend::cpu, Direction::backward}));
        int checked = 0;
        for (const Variant &v : builtin_variants(Direction::backward)) {
            if (v.model != model || v.beam != s.beam || v.form != Form::column_shared) continue;
            const Volume column_shared = backward(y, s, v);
            double num = 0.0, den = 0.0;
            for (size_t k = 0; k < generic.data.size(); k++) {
                const double d = double(generic.data[k]) - column_shared.data[k];
                num += d * d;
                den += double(generic.data[k]) * generic.data[k];
            }
            EXPECT_LE(std::sqrt(num / den), kTolerance) << v.name << " on " << s.name;
            checked++;
        }
        EXPECT_GE(checked, 1) << "no column-shared transpose of " << model << " for " << s.name;
    }
}

}  // namespace

TEST_P(GatherRowSpacing, MatchesTheReference) {
    // A 10 degree full cone over an n^3 volume of 1 mm voxels, magnification
    // 2, its `rows` rows spanning the cone, 4 views away from 45 degrees.
    const double n = double(GetParam().n), half = 5.0 * M_PI / 180.0;
    const double sod = (n / 2.0) / std::sin(half), sdd = 2.0 * sod, height = 2.0 * sdd * std::tan(half);
    Scene s = named_scene("S64");
    s.name = GetParam().name;
    s.volume.shape = {GetParam().n, GetParam().n, GetParam().n};
    s.detector = {GetParam().rows, 2 * GetParam().n};
    const std::vector<GeometryRow> all =
        circular_cone_rows(sod, sdd, height / double(s.detector.cols), height / double(s.detector.rows), 360);
    s.views = {all[5], all[50], all[95], all[140]};
    const SceneTraits traits = analyse_scene(s);
    ASSERT_TRUE(traits.columns_share_in_plane_line) << s.name;
    expect_gathers_match_the_reference(test::random_volume(s.volume.shape, 77u), s);
    expect_transposes_match_the_generic_one(s);
}

INSTANTIATE_TEST_SUITE_P(Rows, GatherRowSpacing,
                         ::testing::Values(RowSpacing{"rows about a voxel apart", "VoxelRows", 64, 64},
                                           RowSpacing{"rows an eighth of a voxel apart", "DenseRows", 64, 512},
                                           RowSpacing{"rows eight voxels apart", "SparseRows", 64, 8},
                                           RowSpacing{"a line shorter than a window", "ShortLine", 8, 16}),
                         [](const ::testing::TestParamInfo<RowSpacing> &info) { return info.param.tag; });

// Past column_shared_cached_volume_voxels the CPU column-shared forms take a
// block of columns through all views in turn (schedules/cpu_simd.h), a
// specialisation of their schedule that the smaller test volumes never
// reach: every such variant, plane blocks and gathers, on a 176^3 volume (a
// 10 degree full cone, 32 rows, 8 views) against the reference.
TEST(ColumnSharedForms, VolumesPastTheCacheMatchTheReference) {
    const int64_t n = 176;
    ASSERT_GT(n * n * n, column_shared_cached_volume_voxels);
    const double half = 5.0 * M_PI / 180.0;
    const double sod = (double(n) / 2.0) / std::sin(half), sdd = 2.0 * sod, height = 2.0 * sdd * std::tan(half);
    Scene s = named_scene("S64");
    s.name = "S176 cone of 10 degrees";
    s.volume.shape = {n, n, n};
    s.detector = {32, 2 * n};
    const std::vector<GeometryRow> all =
        circular_cone_rows(sod, sdd, height / double(s.detector.cols), height / double(s.detector.rows), 360);
    s.views.clear();
    for (int k : {5, 50, 95, 140, 187, 230, 275, 322}) s.views.push_back(all[size_t(k)]);
    expect_variants_match_the_reference(test::random_volume(s.volume.shape, 31u), s, [&](const Variant &v) {
        return v.form == Form::column_shared && v.backend == Backend::cpu && test::can_run(v, s);
    });
}

// ---- the generic form where z never drives -----------------------------------

// The built-in variants `take` admits against the reference on a random volume
// with one NaN voxel: NaN in exactly the reference's NaN pixels (the rays that
// sample that voxel with a weight), the others within the tolerance. Where a
// sampling point has an integer z, its ceiling is read as floor + 1 with weight
// 0 (schedules/gather_instructions.h): the voxel above must then stay out.
void expect_nan_only_where_the_reference_has_it(const Scene &s, const std::function<bool(const Variant &)> &take) {
    Volume volume = test::random_volume(s.volume.shape, 95u);
    volume.at(s.volume.shape[0] / 2, s.volume.shape[1] / 2, 10) = std::numeric_limits<float>::quiet_NaN();
    for (const Model model : {Model::gjp_lin, Model::gjp_spl}) {
        const Projections ref = reference::reference_forward_any(volume, s, model);
        const auto nan_rays = std::count_if(ref.data.begin(), ref.data.end(), [](float x) { return std::isnan(x); });
        ASSERT_GT(nan_rays, 0) << "no ray of " << s.name << " samples the NaN voxel";
        int checked = 0;
        for (const Variant &v : builtin_variants()) {
            if (v.model != model || v.beam != s.beam || !take(v)) continue;
            const Projections out = forward(volume, s, v);
            int differ = 0;
            double error = 0.0, norm = 0.0;
            for (size_t i = 0; i < ref.data.size(); i++) {
                if (std::isnan(ref.data[i]) != std::isnan(out.data[i])) differ++;
                if (std::isnan(ref.data[i]) || std::isnan(out.data[i])) continue;
                error += (double(out.data[i]) - ref.data[i]) * (double(out.data[i]) - ref.data[i]);
                norm += double(ref.data[i]) * ref.data[i];
            }
            EXPECT_EQ(differ, 0) << v.name << " on " << s.name << ": pixels NaN in one of it and the reference";
            EXPECT_LE(std::sqrt(error / norm), kTolerance) << v.name << " on " << s.name;
            checked++;
        }
        EXPECT_GE(checked, 1) << "no variant of " << model << " for " << s.name;
    }
}

// P32 with its rows exactly on voxel centres in z, two rows past each z face
// (4 views): every sampling point has an integer z.
Scene rows_on_voxel_centres_in_z() {
    const int64_t n = 32;
    Scene s = named_scene("P32");
    s.name = "P32, rows on voxel centres";
    s.detector = {n + 4, n + 8};
    const std::vector<GeometryRow> all = circular_parallel_rows(1.0, 1.0, 360);
    s.views = {all[0], all[37], all[90], all[211]};
    return s;
}

// A detector tilted in its plane by 5 degrees, of the scan about z and of the
// same scan about y (relabelled: the rows then step along the pipelines' z):
// the rows of a column no longer share their in-plane line, z never drives.
TEST(GenericWithoutZ, TiltedScansAboutZAndY) {
    for (const BeamKind beam : {BeamKind::cone, BeamKind::parallel})
        for (const int shift : {0, 2}) {
            Scene s = test::tilted(scan_about_z(beam), 5.0);
            if (shift) s = rotate_axes(s, shift);
            const SceneTraits traits = analyse_scene(s);
            ASSERT_FALSE(traits.columns_share_in_plane_line) << s.name;
            ASSERT_FALSE(traits.drives[2]) << s.name;
            expect_variants_match_the_reference(test::random_volume(s.volume.shape, 17u + unsigned(shift)), s,
                                                is_generic_without_z);
            // The runtime takes the variant without z for them, on every ISA
            // that has one, and its generic twin runs every scene.
            for (const Model model : {Model::gjp_lin, Model::gjp_spl}) {
                const Variant &pick = find_variant({model, s});
                EXPECT_EQ(pick.form, Form::generic) << s.name;
                if (pick.isa != Isa::sse41) {
                    EXPECT_FALSE(pick.may_drive[2]) << pick.name << " for " << s.name;
                }
                EXPECT_TRUE(runs_every_scene(generic_variant_of(pick))) << pick.name;
            }
        }
}

// A sheared parallel detector whose rows lie exactly on voxel centres in z,
// two rows past each z face: every z pair has floor = ceiling (the ceiling's
// weight 0), read as floor + 1 (schedules/gather_instructions.h,
// gathered_z_pair): the voxel above, or on the top border plane the pair one
// lower, (N - 1, N), with weights (0, 1).
TEST(GenericWithoutZ, RowsOnVoxelCentresInZ) {
    Scene s = rows_on_voxel_centres_in_z();
    s.name += ", sheared";
    for (GeometryRow &g : s.views)
        for (int k = 0; k < 2; k++) g[size_t(9 + k)] = 0.13 * g[size_t(6 + k)];
    ASSERT_FALSE(analyse_scene(s).columns_share_in_plane_line);
    expect_variants_match_the_reference(test::random_volume(s.volume.shape, 93u), s, is_generic_without_z);
    expect_nan_only_where_the_reference_has_it(s, is_generic_without_z);
}

// Where z drives some ray in the pipelines' axes (views looking along x, y
// and z: whichever axis the runtime makes z drives in one of them), the
// variants without z refuse the scene with a message naming the axis; the
// pick is the generic variant for every scene.
TEST(GenericWithoutZ, RefusesScenesWhereZDrives) {
    Scene s = test::subset_of_named("S32", {0});
    s.views = {{-200.0, 0.0, 0.0, 60.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0},
               {0.0, -200.0, 0.0, 0.0, 60.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 1.0},
               {0.0, 0.0, -200.0, 0.0, 0.0, 60.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0}};
    ASSERT_TRUE(analyse_scene(s).drives[2]);
    const Volume volume = test::random_volume(s.volume.shape, 5u);
    int refused = 0;
    for (const Variant &v : builtin_variants()) {
        if (!is_generic_without_z(v) || v.beam != s.beam) continue;
        try {
            forward(volume, s, v);
            ADD_FAILURE() << v.name << " ran a scene where z drives";
        } catch (const Error &e) {
            EXPECT_TRUE(test::contains_ci(e.what(), "driving axis z")) << e.what();
            refused++;
        }
    }
    EXPECT_GE(refused, 1);
    EXPECT_TRUE(runs_every_scene(find_variant({Model::gjp_lin, s})));
}

// Parallel rays whose rows lie exactly on voxel centres in z, two rows past
// each z face: every sampling point has an integer z, so its floor and ceiling
// neighbours coincide (the ceiling with weight 0), and the top rows clamp onto
// the border plane z = N. The gather reads the ceiling as floor + 1 (schedules/
// gather_instructions.h, ceiling_as_next) only where its weight is not 0, so
// here the floor is read again.
TEST(GatherRowSpacing, RowsOnVoxelCentresInZ) {
    const Scene s = rows_on_voxel_centres_in_z();
    ASSERT_TRUE(analyse_scene(s).columns_share_in_plane_line);
    expect_gathers_match_the_reference(test::random_volume(s.volume.shape, 91u), s);
    expect_nan_only_where_the_reference_has_it(s, is_column_shared_gather);
}
