#pragma once
// The column-shared forward's plane loop over the column's own sampling
// planes: a schedule decision for its CPU-SIMD gather schedule.
//
// The sampling RDom runs over every plane of the volume (0 .. N - 1); its
// predicate, the plane within the column's range (first_plane .. last_plane
// of its rays, gjp_column_shared.h), is in Halide 14 an if inside the row
// loop of the update. The column's line (compute_at the plane loop) is made
// outside that if: at every plane of the volume, also before the column's
// rays enter the volume and after they leave it, and for the columns whose
// rays miss it altogether. Halide trims a loop only where its body is a
// no-op outside a range, which making the line is not.
// This pass narrows the plane loop to the range the predicate admits, where
// every store of the update lies under that predicate and its bounds do not
// change within the loop (they are loads of the column's ray set-up, made
// before the loop). Added by the generator (Pipeline::add_custom_lowering_pass)
// before the plane prefetch, which then keeps to the narrowed loop; a
// pipeline in which it finds no such loop is left as it is.
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "Halide.h"

namespace gjp {

class PlanesOfTheColumn : public Halide::Internal::IRMutator {
public:
    // update: the Func whose update sums over the planes; plane: the sampling
    // RDom's variable name (its loop is named after it).
    PlanesOfTheColumn(std::string update, std::string plane) : update(std::move(update)), plane(std::move(plane)) {}

private:
    using IRMutator::visit;
    std::string update, plane;

    // The loop variable's bounds in one condition (a conjunction of them):
    // lower <= v, v <= upper (or the strict forms).
    static void bounds_in(const Halide::Expr &c, const std::string &v, Halide::Expr &lower, Halide::Expr &upper) {
        using namespace Halide::Internal;
        auto is_v = [&](const Halide::Expr &e) {
            const Variable *x = e.as<Variable>();
            return x && x->name == v;
        };
        if (const And *a = c.as<And>()) {
            bounds_in(a->a, v, lower, upper);
            bounds_in(a->b, v, lower, upper);
        } else if (const LE *le = c.as<LE>()) {
            if (is_v(le->b) && !lower.defined()) lower = le->a;
            else if (is_v(le->a) && !upper.defined()) upper = le->b;
        } else if (const LT *lt = c.as<LT>()) {
            if (is_v(lt->b) && !lower.defined()) lower = lt->a + 1;
            else if (is_v(lt->a) && !upper.defined()) upper = lt->b - 1;
        }
    }

    // What the loop's body binds, stores and calls, and, for every store of
    // the update, the bounds on the loop variable of the ifs around it.
    struct Body : Halide::Internal::IRGraphVisitor {
        using IRGraphVisitor::visit;
        const std::string &update, &v;
        Body(const std::string &update, const std::string &v) : update(update), v(v) {}
        std::set<std::string> bound, stores;
        bool impure_calls = false, unguarded = false;
        std::vector<Halide::Expr> conditions;  // of the enclosing ifs
        std::vector<std::pair<Halide::Expr, Halide::Expr>> guards;

        void visit(const Halide::Internal::LetStmt *op) override {
            bound.insert(op->name);
            IRGraphVisitor::visit(op);
        }
        void visit(const Halide::Internal::Let *op) override {
            bound.insert(op->name);
            IRGraphVisitor::visit(op);
        }
        void visit(const Halide::Internal::For *op) override {
            bound.insert(op->name);
            IRGraphVisitor::visit(op);
        }
        void visit(const Halide::Internal::Allocate *op) override {
            bound.insert(op->name);
            IRGraphVisitor::visit(op);
        }
        void visit(const Halide::Internal::Call *op) override {
            impure_calls |= !op->is_pure() && op->call_type != Halide::Internal::Call::Intrinsic &&
                            op->call_type != Halide::Internal::Call::PureIntrinsic;
            IRGraphVisitor::visit(op);
        }
        void visit(const Halide::Internal::IfThenElse *op) override {
            op->condition.accept(this);
            conditions.push_back(op->condition);
            op->then_case.accept(this);
            conditions.pop_back();
            if (op->else_case.defined()) {
                conditions.push_back(!op->condition);
                op->else_case.accept(this);
                conditions.pop_back();
            }
        }
        void visit(const Halide::Internal::Store *op) override {
            stores.insert(op->name);
            if (op->name == update) {
                Halide::Expr lower, upper;
                for (const Halide::Expr &c : conditions) bounds_in(c, v, lower, upper);
                if (lower.defined() && upper.defined()) guards.emplace_back(lower, upper);
                else unguarded = true;
            }
            IRGraphVisitor::visit(op);
        }
    };

    // e reads nothing the loop binds or stores.
    static bool invariant(const Halide::Expr &e, const Body &body) {
        bool ok = true;
        struct Reads : Halide::Internal::IRGraphVisitor {
            using IRGraphVisitor::visit;
            const Body &body;
            bool &ok;
            Reads(const Body &body, bool &ok) : body(body), ok(ok) {}
            void visit(const Halide::Internal::Variable *op) override { ok &= !body.bound.count(op->name); }
            void visit(const Halide::Internal::Load *op) override {
                ok &= !body.stores.count(op->name);
                IRGraphVisitor::visit(op);
            }
            void visit(const Halide::Internal::Call *op) override {
                ok &= op->is_pure();
                IRGraphVisitor::visit(op);
            }
        } reads(body, ok);
        e.accept(&reads);
        return ok;
    }

    Halide::Internal::Stmt visit(const Halide::Internal::For *op) override {
        using namespace Halide;
        using namespace Halide::Internal;
        Stmt body = mutate(op->body);
        Stmt same = body.same_as(op->body)
                        ? Stmt(op)
                        : For::make(op->name, op->min, op->extent, op->for_type, op->device_api, body);
        if (op->name.find("." + plane) == std::string::npos || op->for_type != ForType::Serial) return same;
        Body b(update, op->name);
        b.bound.insert(op->name);
        body.accept(&b);
        if (b.impure_calls || b.unguarded || b.guards.empty()) return same;
        const Expr lower = b.guards[0].first, upper = b.guards[0].second;
        for (const auto &g : b.guards)
            if (!equal(g.first, lower) || !equal(g.second, upper)) return same;
        if (!invariant(lower, b) || !invariant(upper, b)) return same;
        const std::string first = op->name + ".column_first", last = op->name + ".column_last";
        const Expr first_v = Variable::make(Int(32), first), last_v = Variable::make(Int(32), last);
        Stmt loop = For::make(op->name, first_v, max(last_v - first_v + 1, 0), op->for_type, op->device_api, body);
        loop = LetStmt::make(last, min(op->min + op->extent - 1, upper), loop);
        return LetStmt::make(first, max(op->min, lower), loop);
    }
};

}  // namespace gjp
