#pragma once
// The column-shared transpose's rows added into their plane's z line sixteen
// at a time: a schedule decision for its CPU-SIMD schedule on AVX-512
// (generators/gjp_backward_column_shared.h, schedules/cpu_simd_backward.h).
//
// Per column and sampling plane each row adds its value times w_fl at its
// floor neighbour fl and times w_cl at fl + 1 of a short z line. Halide runs
// that scatter one row at a time (an update at data-dependent places; each
// row's adds wait on the row before's stores), and it took 44% of the
// transpose's time (perf, S256, AVX-512). The rows of a vector step about a
// voxel in z, so their places lie in a window of 32 floats of the line: this
// pass turns the rows' loop into one call of gjp_line_scatter per sixteen
// rows (schedules/gather_instructions/avx512.ll: the window read, the values
// expanded into their places, added, written back; where rows closer than a
// voxel share floors, each run of them summed first; lane by lane where the
// floors fall or leave the window), with the last rows as they were.
// A lowering pass, as the line's address exists only once it is allocated;
// added by the generator (Pipeline::add_custom_lowering_pass). A loop of
// another shape is left as it is.
//
// 2-core AMD EPYC Zen 5 VM (family 26 model 2), gjp-lin, alternating runs of
// the builds with and without it, 2026-12-24: S128 36 views 1.28 -> 1.09 ms
// per projection, one view 1.26 -> 1.02; S256 12 views 10.7-11.1 -> 9.8-10.0
// (gjp-spl alike). The scatter fell from 44% of the samples to 18%; at S256
// the two volume lines each plane reads, adds to and writes back now take
// over half (memory-bound: prefetching them did not help, see
// schedules/cpu_simd_backward.h). AVX2 has no expand instruction: its
// transpose keeps the scalar scatter. (Tried there: eight rows per call, each
// row's value added to the places of a 16-float window equal to its own by a
// compare and masked add per row, the window read and written once: 2-core
// AMD EPYC Zen 3 VM, AVX2, 2026-12-25, gjp bench --scene S256 --views 12,
// three alternating runs, chunks 14.9-15.3 -> 25.7-26.0 ms per projection:
// about 16 instructions per row against the scalar loop's 12, and each
// window's load overlapping the last one's store.)
// The runs of rows that share a floor (S256's rows are closer than a voxel
// in the planes near the source) had still gone lane by lane, 24% of the
// chunked transpose's samples; summed in the window instead (2026-12-25,
// same VM, AVX-512, three alternating runs): gjp bench --scene S256 --views
// 12, views outer 13.3-14.2 -> 11.1-12.2 ms per projection, chunks
// 8.8-11.4 -> 8.8-9.4 (within noise); one SART iteration on S128 (360
// views), its backprojections 0.57-0.66 -> 0.53-0.55 s.
#include <string>
#include <utility>
#include <vector>

#include "Halide.h"
#include "gather_instructions.h"

namespace gjp {

class LineScatterWindows : public Halide::Internal::IRMutator {
public:
    // line: the z line's Func; rows: the RDom variable of the rows' loop.
    LineScatterWindows(std::string line, std::string rows) : line(std::move(line)), rows(std::move(rows)) {}

private:
    using IRMutator::visit;
    std::string line, rows;
    static constexpr int lanes = 16, window = 32;

    // The line gets a window's worth of floats to spare past its end, so that
    // a window read from any of its places stays inside it. (What the
    // windows write there, their own values plus 0, nothing reads.)
    Halide::Internal::Stmt visit(const Halide::Internal::Allocate *op) override {
        if (op->name != line) return IRMutator::visit(op);
        return with_spare_floats(op, window, mutate(op->body));
    }

    // The statements of a loop body of lets and blocks, in order, each with
    // the lets above it substituted; anything else is kept whole.
    static void flatten(const Halide::Internal::Stmt &s, std::vector<Halide::Internal::Stmt> *out) {
        using namespace Halide::Internal;
        if (const LetStmt *let = s.as<LetStmt>()) {
            flatten(substitute(let->name, let->value, let->body), out);
        } else if (const Block *block = s.as<Block>()) {
            flatten(block->first, out);
            flatten(block->rest, out);
        } else {
            out->push_back(s);
        }
    }

    // `line[at] = line[at] + value` (either order of the sum): at and value.
    bool added_into_line(const Halide::Internal::Stmt &s, Halide::Expr *at, Halide::Expr *value) const {
        using namespace Halide::Internal;
        const Store *st = s.as<Store>();
        const Add *sum = st && st->name == line && st->value.type().is_scalar() ? st->value.as<Add>() : nullptr;
        if (!sum) return false;
        for (const auto &[old_value, added] : {std::pair{sum->a, sum->b}, std::pair{sum->b, sum->a}}) {
            const Load *l = old_value.as<Load>();
            if (l && l->name == line && equal(l->index, st->index)) {
                *at = st->index, *value = added;
                return true;
            }
        }
        return false;
    }

    // e with the row variable r = base + lane: vectors of sixteen rows
    // (`failed` where e has a node over r that this does not widen).
    class Widen : public Halide::Internal::IRMutator {
    public:
        Widen(const std::string &row, Halide::Expr base) : row(row), base(std::move(base)) {}
        bool failed = false;

    private:
        using IRMutator::visit;
        const std::string &row;
        Halide::Expr base;

        static Halide::Expr wide(const Halide::Expr &e) {
            return e.type().is_vector() ? e : Halide::Internal::Broadcast::make(e, lanes);
        }
        Halide::Expr visit(const Halide::Internal::Variable *op) override {
            return op->name == row ? Halide::Internal::Ramp::make(base, 1, lanes) : Halide::Expr(op);
        }
        Halide::Expr visit(const Halide::Internal::Load *op) override {
            using namespace Halide::Internal;
            const Halide::Expr index = mutate(op->index);
            if (index.type().is_scalar()) return op;
            return Load::make(op->type.with_lanes(lanes), op->name, index, op->image, op->param, const_true(lanes),
                              ModulusRemainder());
        }
        template <typename Op>
        Halide::Expr widen_both(const Op *op) {
            const Halide::Expr a = mutate(op->a), b = mutate(op->b);
            if (a.type().is_scalar() && b.type().is_scalar()) return Op::make(a, b);
            return Op::make(wide(a), wide(b));
        }
        Halide::Expr visit(const Halide::Internal::Add *op) override { return widen_both(op); }
        Halide::Expr visit(const Halide::Internal::Sub *op) override { return widen_both(op); }
        Halide::Expr visit(const Halide::Internal::Mul *op) override { return widen_both(op); }
        // Any other node over the row variable: not widened.
        Halide::Expr visit(const Halide::Internal::Call *op) override { return refuse(op); }
        Halide::Expr visit(const Halide::Internal::Select *op) override { return refuse(op); }
        Halide::Expr visit(const Halide::Internal::Cast *op) override { return refuse(op); }
        Halide::Expr visit(const Halide::Internal::Min *op) override { return refuse(op); }
        Halide::Expr visit(const Halide::Internal::Max *op) override { return refuse(op); }
        Halide::Expr visit(const Halide::Internal::Div *op) override { return refuse(op); }
        Halide::Expr visit(const Halide::Internal::Mod *op) override { return refuse(op); }
        Halide::Expr visit(const Halide::Internal::Let *op) override { return refuse(op); }
        template <typename T>
        Halide::Expr refuse(const T *op) {
            if (Halide::Internal::expr_uses_var(Halide::Expr(op), row)) failed = true;
            return op;
        }
    };

    Halide::Internal::Stmt visit(const Halide::Internal::For *op) override {
        using namespace Halide;
        using namespace Halide::Internal;
        if (op->name.find("." + rows) == std::string::npos || op->for_type != ForType::Serial)
            return IRMutator::visit(op);
        // Two adds, at `at` and at `at` + 1.
        std::vector<Stmt> stores;
        flatten(op->body, &stores);
        Expr at_fl, at_cl, a, b;
        if (stores.size() != 2 || !added_into_line(stores[0], &at_fl, &a) || !added_into_line(stores[1], &at_cl, &b) ||
            !is_const_one(simplify(at_cl - at_fl)) || at_fl.type() != Int(32))
            return IRMutator::visit(op);
        const std::string vectors = op->name + ".vectors";
        Widen widen(op->name, op->min + Variable::make(Int(32), vectors) * lanes);
        const Expr at_v = widen.mutate(at_fl), a_v = widen.mutate(a), b_v = widen.mutate(b);
        if (widen.failed || !at_v.type().is_vector() || !a_v.type().is_vector() || !b_v.type().is_vector())
            return IRMutator::visit(op);
        const Expr origin = Broadcast::make(reinterpret(UInt(64), Variable::make(Handle(), line)), lanes);
        const Stmt add =
            Evaluate::make(Call::make(Int(32, lanes), "gjp_line_scatter", {origin, at_v, a_v, b_v}, Call::Extern));
        const Expr whole = op->extent / lanes, done = op->min + whole * lanes;
        const Stmt in_vectors = For::make(vectors, 0, whole, ForType::Serial, op->device_api, add);
        const Stmt rest =
            For::make(op->name, done, op->min + op->extent - done, ForType::Serial, op->device_api, op->body);
        return Block::make(in_vectors, rest);
    }
};

}  // namespace gjp
