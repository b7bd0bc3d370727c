// Operator plans (runtime/include/gjp/plan.h) on every path they take: the
// generic and the column-shared forward form, their matched transposes and
// the voxel-driven backprojector, cone and parallel beams.
//
// - forward plans against the double-precision reference of the model
//   (tests/reference), on views given out of order;
// - views 0..k and then k+1..n give what one call over all views gives:
//   exactly for the forward plans (each projection is computed alone), to
//   float32 reassociation for the backward ones (a sum over views);
// - the adjoint identity <A_S x, y> = <x, A_S^T y> on a subset S of views, in
//   double, for every matched pair;
// - bad input: a view outside the scene, projections of the wrong size, a
//   variant of the other direction;
// - two threads on one plan get what one thread gets.
#include <cmath>
#include <functional>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "algorithm1.h"
#include "gjp/backward.h"
#include "gjp/error.h"
#include "gjp/plan.h"
#include "gjp/reconstruction.h"
#include "test_util.h"

namespace {

using namespace gjp;

struct PlanCase {
    std::string label;
    Scene scene;
};

using test::tilted;

// Scans about z (the column-shared form runs them) and tilted ones that
// only the generic form runs, for both beams.
std::vector<PlanCase> cases() {
    return {{"S32", test::subset_of_named("S32", {0, 11, 45, 90, 200, 359})},
            {"P32", test::subset_of_named("P32", {3, 60, 170})},
            {"small_cone_tilted", tilted(test::small_scene(BeamKind::cone), 7.0)},
            {"small_parallel_tilted", tilted(test::small_scene(BeamKind::parallel), 7.0)}};
}

std::vector<const Variant *> forward_variants(const Scene &s, Model model) {
    const Variant &generic = find_variant({model, s.beam});
    const Variant &picked = find_variant({model, s});
    std::vector<const Variant *> out{&generic};
    if (&picked != &generic) out.push_back(&picked);
    return out;
}

std::vector<const Variant *> backward_variants(const Scene &s, Model model) {
    const Variant &generic = find_variant({model, s.beam, Backend::cpu, Direction::backward});
    const Variant &picked = find_variant({model, s, Backend::cpu, Direction::backward});
    std::vector<const Variant *> out{&generic};
    if (&picked != &generic) out.push_back(&picked);
    return out;
}

ViewSubset range(int64_t first, int64_t end) {
    ViewSubset v;
    for (int64_t k = first; k < end; k++) v.push_back(k);
    return v;
}

double dot(const std::vector<float> &a, const std::vector<float> &b) {
    double s = 0.0;
    for (size_t i = 0; i < a.size(); i++) s += double(a[i]) * double(b[i]);
    return s;
}

class Plans : public ::testing::TestWithParam<Model> {};

TEST_P(Plans, ForwardMatchesTheDoubleReferenceOnViewsOutOfOrder) {
    const Model model = GetParam();
    std::set<Form> forms;
    for (const PlanCase &c : cases()) {
        const Volume x = test::random_volume(c.scene.volume.shape, 7u);
        const ViewSubset views{2, 0, int64_t(c.scene.n_angles()) - 1};
        const Projections reference = reference_forward(x, restrict_views(c.scene, views), model);
        for (const Variant *v : forward_variants(c.scene, model)) {
            SCOPED_TRACE(c.label + " " + v->name);
            const ForwardPlan plan(*v, c.scene);
            EXPECT_LE(test::rel_l2(reference, plan.forward(x, views)), 1e-5);
            forms.insert(v->form);
        }
    }
    EXPECT_EQ(forms, (std::set<Form>{Form::generic, Form::column_shared}));  // both forms were run
}

TEST_P(Plans, ViewsInTwoCallsEqualOneCall) {
    const Model model = GetParam();
    for (const PlanCase &c : cases()) {
        const Scene &s = c.scene;
        const int64_t n = s.n_angles(), k = n / 2;
        const Volume x = test::random_volume(s.volume.shape, 8u);
        for (const Variant *v : forward_variants(s, model)) {
            SCOPED_TRACE(c.label + " " + v->name);
            const ForwardPlan plan(*v, s);
            const std::vector<float> native = plan.layout().from_volume(x);
            const size_t image = size_t(s.detector.rows * s.detector.cols);
            std::vector<float> whole(size_t(n) * image), split(size_t(n) * image);
            plan.forward(native.data(), all_views(n), whole.data());
            plan.forward(native.data(), range(0, k), split.data());
            plan.forward(native.data(), range(k, n), split.data() + size_t(k) * image);
            EXPECT_EQ(whole, split);
        }
        std::vector<const Variant *> backs = backward_variants(s, model);
        backs.push_back(&find_variant({Model::voxel_driven, s.beam, Backend::cpu, Direction::backward}));
        const Projections y = ForwardPlan(find_variant({model, s.beam}), s).forward(x);
        for (const Variant *v : backs) {
            SCOPED_TRACE(c.label + " " + v->name);
            const BackwardPlan plan(*v, s);
            const size_t image = size_t(s.detector.rows * s.detector.cols);
            std::vector<float> whole = plan.layout().zeros(), first = whole, second = whole;
            plan.backward(y.data.data(), all_views(n), whole.data());
            plan.backward(y.data.data(), range(0, k), first.data());
            plan.backward(y.data.data() + size_t(k) * image, range(k, n), second.data());
            for (size_t i = 0; i < first.size(); i++) first[i] += second[i];
            EXPECT_LE(test::rel_l2(whole, first), 1e-6);
        }
    }
}

// A band of rows (what a z-slab's rays reach, slabs.cpp) is those rows of the
// whole images, bit for bit (each ray is computed alone), and the rows
// outside it are left untouched; bands of one row, at either edge, and one
// narrower than a vector.
TEST_P(Plans, ABandOfRowsEqualsThoseRowsOfTheWholeImages) {
    const Model model = GetParam();
    for (const PlanCase &c : cases()) {
        const Scene &s = c.scene;
        const int64_t n = s.n_angles(), rows = s.detector.rows, cols = s.detector.cols;
        const Volume x = test::random_volume(s.volume.shape, 9u);
        const std::vector<DetectorRows> bands{{0, 1}, {rows - 1, 1}, {rows / 3, 3}, {1, rows - 2}};
        for (const Variant *v : forward_variants(s, model)) {
            const ForwardPlan plan(*v, s);
            const std::vector<float> native = plan.layout().from_volume(x);
            const size_t image = size_t(rows * cols);
            std::vector<float> whole(size_t(n) * image);
            plan.forward(native.data(), all_views(n), whole.data());
            for (const DetectorRows &band : bands) {
                SCOPED_TRACE(c.label + " " + v->name + " rows " + std::to_string(band.first) + " +" +
                             std::to_string(band.count));
                const float untouched = -7.0f;
                std::vector<float> out(whole.size(), untouched);
                plan.forward(native.data(), all_views(n), out.data(), band);
                for (int64_t k = 0; k < n; k++)
                    for (int64_t r = 0; r < rows; r++) {
                        const bool in_band = r >= band.first && r < band.first + band.count;
                        const size_t at = size_t(k) * image + size_t(r * cols);
                        const std::vector<float> got(&out[at], &out[at] + cols);
                        const std::vector<float> want = in_band ? std::vector<float>(&whole[at], &whole[at] + cols)
                                                                : std::vector<float>(size_t(cols), untouched);
                        ASSERT_EQ(got, want) << "view " << k << ", row " << r;
                    }
            }
        }
    }
    const ForwardPlan plan(find_variant({model, cases()[0].scene.beam}), cases()[0].scene);
    std::vector<float> out(size_t(cases()[0].scene.detector.rows * cases()[0].scene.detector.cols));
    EXPECT_THROW(plan.forward(plan.layout().zeros().data(), {0}, out.data(), {cases()[0].scene.detector.rows, 1}),
                 Error);
}

TEST_P(Plans, AdjointIdentityOnASubsetOfViews) {
    const Model model = GetParam();
    int pairs = 0;
    for (const PlanCase &c : cases()) {
        const Scene &s = c.scene;
        const ViewSubset views{int64_t(s.n_angles()) - 1, 1};
        const Volume x = test::random_volume(s.volume.shape, 9u);
        Projections y(int64_t(views.size()), s.detector.rows, s.detector.cols);
        const Volume yv = test::random_volume({s.detector.cols, s.detector.rows, int64_t(views.size())}, 10u);
        y.data = yv.data;
        for (const Variant *f : forward_variants(s, model))
            for (const Variant *b : backward_variants(s, model)) {
                if (f->form != b->form) continue;  // each form against its own transpose
                SCOPED_TRACE(c.label + " " + f->name + " / " + b->name);
                const ProjectorPair pair(s, *f, *b);
                const double lhs = dot(pair.forward(x, views).data, y.data);
                const double rhs = dot(x.data, pair.backward(y, views).data);
                EXPECT_NEAR(lhs, rhs, 1e-5 * std::fabs(lhs));
                pairs++;
            }
    }
    // Generic and column-shared on S32 and P32; on the tilted scenes the
    // generic variant and the pick without z, each with the generic transpose.
    EXPECT_EQ(pairs, 8);
}

TEST_P(Plans, TwoThreadsOnOnePlanGetWhatOneGets) {
    const Scene s = test::subset_of_named("S32", {0, 90, 180, 270});
    const ForwardPlan plan(find_variant({GetParam(), s}), s);
    const std::vector<float> native = plan.layout().from_volume(test::random_volume(s.volume.shape, 11u));
    const size_t size = size_t(s.n_angles() * s.detector.rows * s.detector.cols);
    std::vector<float> alone(size), a(size), b(size);
    plan.forward(native.data(), all_views(s.n_angles()), alone.data());
    std::thread t1([&] { plan.forward(native.data(), all_views(s.n_angles()), a.data()); });
    std::thread t2([&] { plan.forward(native.data(), all_views(s.n_angles()), b.data()); });
    t1.join();
    t2.join();
    EXPECT_EQ(a, alone);
    EXPECT_EQ(b, alone);
}

INSTANTIATE_TEST_SUITE_P(Models, Plans, ::testing::Values(Model::gjp_lin, Model::gjp_spl),
                         [](const auto &info) { return test::param_name(info.param); });

std::string error_of(const std::function<void()> &f) {
    try {
        f();
    } catch (const Error &e) {
        return e.what();
    }
    return "";
}

TEST(PlansRefuse, AViewOutsideTheScene) {
    const Scene s = test::subset_of_named("S32", {0, 90});
    const ForwardPlan plan(find_variant({Model::gjp_lin, s.beam}), s);
    const std::string msg = error_of([&] { plan.forward(Volume(s.volume.shape, 1.0f), ViewSubset{0, 7}); });
    EXPECT_NE(msg.find("view 7 is not in the scene's 2 views"), std::string::npos) << msg;
}

TEST(PlansRefuse, ProjectionsOfTheWrongSize) {
    const Scene s = test::subset_of_named("S32", {0, 90});
    const BackwardPlan plan(find_variant({Model::gjp_lin, s.beam, Backend::cpu, Direction::backward}), s);
    const std::string msg = error_of([&] { plan.backward(Projections(2, 31, 32), ViewSubset{0, 1}); });
    EXPECT_NE(msg.find("do not match"), std::string::npos) << msg;
}

TEST(PlansRefuse, AVariantOfTheOtherDirection) {
    const Scene s = test::subset_of_named("S32", {0});
    const std::string msg = error_of([&] {
        ForwardPlan(find_variant({Model::gjp_lin, s.beam, Backend::cpu, Direction::backward}), s);
    });
    EXPECT_NE(msg.find("not a forward one"), std::string::npos) << msg;
    const std::string back = error_of([&] { BackwardPlan(find_variant({Model::gjp_lin, s.beam}), s); });
    EXPECT_NE(back.find("not a backprojector"), std::string::npos) << back;
}

TEST(PlansRefuse, AVolumeOfTheWrongShape) {
    const Scene s = test::subset_of_named("S32", {0});
    const ForwardPlan plan(find_variant({Model::gjp_lin, s.beam}), s);
    const std::string msg = error_of([&] { plan.forward(Volume({32, 32, 31}, 1.0f), ViewSubset{0}); });
    EXPECT_NE(msg.find("32x32x31"), std::string::npos) << msg;
}

}  // namespace
