#pragma once
// Reads at computed addresses as x86 instructions Halide 14 does not emit: a
// schedule decision for the CPU forms whose lanes read computed addresses.
//
// Halide 14 turns a vectorised load at computed indices into one scalar load
// and one insert per lane (and the index extractions before them). Here the
// same loads become calls of functions written in LLVM IR
// (schedules/gather_instructions/<isa>.ll, linked into the pipeline as
// Halide's ExternalCode), whose vector versions (name x8 for AVX2, x16 for
// AVX-512) Halide finds by their names and calls instead of scalarising;
// LLVM inlines them.
//
// - The column-shared form's gather schedule (LineWindowReads, below): each
//   vector of rows reads its z neighbours from a window of one plane's line,
//   two dense loads and permutes, as the hand-written kernel does
//   (tools/baselines/hand_simd.h). gjp-lin S256, gjp bench --views 36, 2-core
//   AMD EPYC Zen 5 VM (family 26 model 2), 2026-12-24, alternating runs of
//   the old and new binaries: AVX-512 9.4-9.6 -> 5.5-5.8 ms per projection,
//   AVX2 9.2-9.6 -> 7.2-7.7 (the window alone 8.8-9.0; its start from the
//   end lanes rather than a reduction over all of them, the rest; floor and
//   ceil of sixteen lanes as one vrndscaleps each, 6.1-6.3 -> 5.5-5.7 on
//   AVX-512; a row's two z neighbours from one window, gjp_line_pair, 5-7%
//   more on AVX2 and for gjp-spl, none for gjp-lin on AVX-512, in three
//   alternating runs of 7).
// - The generic form (gathered_voxel, GeneratorParam gathers, off by
//   default): its four neighbours per sample as vgatherdps. Slower than
//   Halide's scalar loads on the Zen 5 VM (RTK tilted scan, 36 views: AVX2
//   21.5 -> 35.6 ms, AVX-512 27.4 -> 35.4), as gathers were in the
//   hand-written kernel on Zen 1 (42 against 16 ms); a knob of gjp tune's
//   sweep for the CPUs where gathers are fast. Tried there too and left
//   out: each neighbour read from two windows of the volume (from the first
//   and the last lane, a vector of rows meeting one or two volume lines per
//   plane) with the other lanes gathered, 21.6 -> 34.0 ms on AVX2 and
//   17.9 -> 25.7 on AVX-512 (tilted scan, alternating runs).
#include <functional>
#include <string>
#include <utility>
#include <vector>

#include "Halide.h"

namespace gjp {

// The bitcode of schedules/gather_instructions/<isa>.ll (built by CMake into
// the generator) for each ISA the target has (avx2; avx512 adds the sixteen-
// lane versions), by ISA; none for a target without AVX2.
std::vector<std::pair<std::string, const std::vector<uint8_t> *>> gather_bitcode(const Halide::Target &target);

// volume(z, y, x) of the stored input `stored` (min and strides as the
// buffer has them), read through gjp_voxel.
inline Halide::Expr gathered_voxel(const Halide::ImageParam &stored, const int stored_dim_of_axis[3],
                                   const Halide::Expr &x, const Halide::Expr &y, const Halide::Expr &z) {
    using namespace Halide;
    const Expr at[3] = {x, y, z};
    Expr index = 0;
    for (int k = 0; k < 3; k++) {
        const int d = stored_dim_of_axis[k];
        index += (at[k] - stored.dim(d).min()) * stored.dim(d).stride();
    }
    Expr host = Internal::Variable::make(Handle(), stored.name(), stored.parameter());
    return Internal::Call::make(Float(32), "gjp_voxel", {reinterpret(UInt(64), host), index},
                                Internal::Call::PureExtern);
}

// A lowering pass for the column-shared form's gather schedule: its rows'
// reads of one plane's line (the internal buffer `line`) are vector loads at
// computed indices, which Halide 14 scalarises. A row's z pair, w_fl line(fl)
// +- w_cl line(cl), becomes one call of gjp_line_pair (address, indices,
// weights, length of the allocation): a window of the line read with two
// dense loads and permutes wherever the vector's rows lie within it (rows
// about a voxel apart in z), a gather instruction elsewhere, so any row
// spacing stays exact. A lowering pass, not a call in the algorithm, since
// the line's address exists only once its allocation does. Added by the
// generator (Pipeline::add_custom_lowering_pass), it runs after
// vectorisation; other loads stay as they are.
class LineWindowReads : public Halide::Internal::IRMutator {
public:
    explicit LineWindowReads(std::string line) : line(std::move(line)) {}

private:
    using IRMutator::visit;
    std::string line;
    Halide::Expr length;  // floats in the line's allocation, inside it

    Halide::Internal::Stmt visit(const Halide::Internal::Allocate *op) override {
        if (op->name != line) return IRMutator::visit(op);
        const Halide::Expr outer = length;
        length = 1;
        for (const Halide::Expr &e : op->extents) length = length * e;
        Halide::Internal::Stmt s = IRMutator::visit(op);
        length = outer;
        return s;
    }

    // A load at computed indices of lanes that gjp_line_pair takes.
    bool is_line_gather(const Halide::Internal::Load *op) const {
        const int lanes = op ? op->type.lanes() : 0;
        return op && op->name == line && length.defined() && (lanes == 8 || lanes == 16) &&
               op->type.element_of() == Halide::Float(32) && !op->index.as<Halide::Internal::Ramp>() &&
               Halide::Internal::is_const_one(op->predicate);
    }

    // The line's address and length, as vectors of `lanes`.
    std::vector<Halide::Expr> line_args(int lanes) const {
        using namespace Halide;
        Expr origin = reinterpret(UInt(64), Internal::Variable::make(Handle(), line));
        return {Internal::Broadcast::make(origin, lanes), Internal::Broadcast::make(length, lanes)};
    }

    // load * weight, either way round: the load, with its weight in `weight`.
    const Halide::Internal::Load *weighted_line_gather(const Halide::Expr &e, Halide::Expr *weight) const {
        const Halide::Internal::Mul *m = e.as<Halide::Internal::Mul>();
        if (!m) return nullptr;
        for (const auto &[load, w] : {std::pair{m->a, m->b}, std::pair{m->b, m->a}}) {
            const Halide::Internal::Load *l = load.as<Halide::Internal::Load>();
            if (is_line_gather(l)) return *weight = w, l;
        }
        return nullptr;
    }

    // A row's z pair, w_fl line(fl) +- w_cl line(cl), as one gjp_line_pair:
    // both neighbours from one window.
    Halide::Expr z_pair(const Halide::Expr &a, const Halide::Expr &b, bool minus, const Halide::Type &type) {
        using namespace Halide;
        Expr w_a, w_b;
        const Internal::Load *la = weighted_line_gather(a, &w_a), *lb = weighted_line_gather(b, &w_b);
        if (!la || !lb || la->type != lb->type) return Expr();
        const std::vector<Expr> at = line_args(type.lanes());
        return Internal::Call::make(
            type, "gjp_line_pair",
            {at[0], mutate(la->index), mutate(w_a), mutate(lb->index), minus ? -mutate(w_b) : mutate(w_b), at[1]},
            Internal::Call::PureExtern);
    }

    Halide::Expr visit(const Halide::Internal::Add *op) override {
        const Halide::Expr pair = z_pair(op->a, op->b, false, op->type);
        return pair.defined() ? pair : IRMutator::visit(op);
    }

    Halide::Expr visit(const Halide::Internal::Sub *op) override {
        const Halide::Expr pair = z_pair(op->a, op->b, true, op->type);
        return pair.defined() ? pair : IRMutator::visit(op);
    }
};

}  // namespace gjp
