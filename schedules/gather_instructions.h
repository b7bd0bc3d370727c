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
//   alternating runs of 7). Then (2026-12-24, same VM, S256, 12 views,
//   with the line's prefetch of schedules/plane_prefetch.h in place, AVX2
//   4.6 -> 3.75 ms and AVX-512 2.9 -> 2.55 in all, the pass's share below):
//   the window's start found in vector registers (one permute and one min of
//   the end lanes), its test as one vptest / vptestmd, the blend mask by a
//   shift; no clamp of the start (the line's allocation has a window to
//   spare past its end); the line's min, which Halide subtracts from both
//   indices, moved into the address; and the ceiling read as floor + 1 (see
//   ceiling_as_next). Later the same day, that ceiling read as the floor
//   again where its weight is 0, so that a NaN voxel just above integer-z
//   samples stays out of their rays, as in Algorithm 1: S256, 12 views, four
//   alternating runs of 7, AVX2 4.54 -> 4.76 ms (median), AVX-512 3.43 ->
//   3.46 (the result's select instead: AVX2 +8%).
// - The generic form where z never drives (gathered_z_pair, GeneratorParam
//   z_pairs, on by default; the built-in *_cpu_xy variants): each z pair of
//   voxels as one 64-bit load per lane, two lanes' floats apart by permutes.
//   RTK's tilted scan, Zen 5 VM, 36 views, one run: AVX-512 23.66 -> 14.83
//   ms, AVX2 28.33 -> 18.25 (1.2-1.3x in alternating runs without RTK); the
//   pairs as vgatherdpd instead, 1.8x the scalar loads' time.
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

// Links that bitcode into a generator's pipeline (its externs map); false
// where the target has none, and where it indexes with 64 bits
// (large_buffers: the instructions take 32-bit indices; such a pipeline
// reads with Halide's own loads).
inline bool link_gather_instructions(const Halide::Target &target, Halide::GeneratorContext::ExternsMap &externs) {
    if (target.has_feature(Halide::Target::LargeBuffers)) return false;
    const auto modules = gather_bitcode(target);
    for (const auto &[isa, bitcode] : modules) {
        const std::string name = "gjp.gather_instructions." + isa;
        externs.emplace(name, Halide::ExternalCode::bitcode_wrapper(target, *bitcode, name));
    }
    return !modules.empty();
}

// The float index of volume(z, y, x) in the stored input `stored` (min and
// strides as the buffer has them), and the buffer's address as an integer.
inline Halide::Expr stored_index(const Halide::ImageParam &stored, const int stored_dim_of_axis[3],
                                 const Halide::Expr &x, const Halide::Expr &y, const Halide::Expr &z) {
    const Halide::Expr at[3] = {x, y, z};
    Halide::Expr index = 0;
    for (int k = 0; k < 3; k++) {
        const int d = stored_dim_of_axis[k];
        index += (at[k] - stored.dim(d).min()) * stored.dim(d).stride();
    }
    return index;
}

inline Halide::Expr stored_address(const Halide::ImageParam &stored) {
    using namespace Halide;
    return reinterpret(UInt(64), Internal::Variable::make(Handle(), stored.name(), stored.parameter()));
}

// volume(z, y, x) of the stored input `stored`, read through gjp_voxel.
inline Halide::Expr gathered_voxel(const Halide::ImageParam &stored, const int stored_dim_of_axis[3],
                                   const Halide::Expr &x, const Halide::Expr &y, const Halide::Expr &z) {
    return Halide::Internal::Call::make(Halide::Float(32), "gjp_voxel",
                                        {stored_address(stored), stored_index(stored, stored_dim_of_axis, x, y, z)},
                                        Halide::Internal::Call::PureExtern);
}

// w_fl volume(fl, y, x) + w_cl volume(cl, y, x) of the stored input `stored`
// (z its dense dimension), read through gjp_voxel_pair: both voxels with one
// 64-bit read per lane, the ceiling as fl + 1. That is exact for a z pair of
// axis_neighbours (generators/gjp_algorithm.h): cl is fl + 1, or fl with
// weight 0, and a term of weight 0 is left out, not added as 0 * its value
// (which a NaN voxel above the floor would make NaN). Only on the top border
// plane (fl = N) would fl + 1 leave the z line; there the pair is read one
// lower, (N - 1, N) with weights (0, w_fl).
inline Halide::Expr gathered_z_pair(const Halide::ImageParam &stored, const int stored_dim_of_axis[3],
                                    const Halide::Expr &x, const Halide::Expr &y, const Halide::Expr &fl,
                                    const Halide::Expr &w_fl, const Halide::Expr &w_cl) {
    using namespace Halide;
    const Expr at_top = fl >= stored.dim(stored_dim_of_axis[2]).max();
    const Expr index = stored_index(stored, stored_dim_of_axis, x, y, select(at_top, fl - 1, fl));
    return Internal::Call::make(Float(32), "gjp_voxel_pair",
                                {stored_address(stored), index, select(at_top, 0.0f, w_fl), select(at_top, w_fl, w_cl)},
                                Internal::Call::PureExtern);
}

// The floats of an allocation: the product of its extents.
inline Halide::Expr allocation_length(const Halide::Internal::Allocate *op) {
    Halide::Expr length = 1;
    for (const Halide::Expr &e : op->extents) length = length * e;
    return length;
}

// The allocation as one extent with `spare` floats past its end, around `body`.
inline Halide::Internal::Stmt with_spare_floats(const Halide::Internal::Allocate *op, int spare,
                                                const Halide::Internal::Stmt &body) {
    return Halide::Internal::Allocate::make(op->name, op->type, op->memory_type, {allocation_length(op) + spare},
                                            op->condition, body, op->new_expr, op->free_function);
}

// A lowering pass for the column-shared form's gather schedule: its rows'
// reads of one plane's line (the internal buffer `line`) are vector loads at
// computed indices, which Halide 14 scalarises. A row's z pair, w_fl line(fl)
// +- w_cl line(cl), becomes one call of gjp_line_pair (address, indices,
// weights): a window of the line read with two dense loads and permutes
// wherever the vector's rows lie within it (rows about a voxel apart in z), a
// gather instruction elsewhere, so any row spacing stays exact. A lowering
// pass, not a call in the algorithm, since the line's address exists only
// once its allocation does. Added by the generator
// (Pipeline::add_custom_lowering_pass), it runs after vectorisation; other
// loads stay as they are.
class LineWindowReads : public Halide::Internal::IRMutator {
public:
    explicit LineWindowReads(std::string line) : line(std::move(line)) {}

private:
    using IRMutator::visit;
    std::string line;
    static constexpr int window_slack = 32;
    bool inside = false;  // within the line's allocation

    // The line's allocation gets a window's worth of floats to spare past its
    // end (two vectors of sixteen), so a window read from any of its indices
    // stays inside it: no clamp of the window's start per vector of rows.
    // (The spare floats are zeros: a row at the line's top reads the one past
    // it, with weight 0, where its ceiling is read as floor + 1, below.)
    Halide::Internal::Stmt visit(const Halide::Internal::Allocate *op) override {
        using namespace Halide;
        using namespace Halide::Internal;
        if (op->name != line) return IRMutator::visit(op);
        const bool outer = inside;
        inside = true;
        Stmt body = mutate(op->body);
        inside = outer;
        const Stmt zeros =
            Store::make(line, Broadcast::make(0.0f, window_slack), Ramp::make(allocation_length(op), 1, window_slack),
                        Parameter(), const_true(window_slack), ModulusRemainder());
        return with_spare_floats(op, window_slack, Block::make(zeros, body));
    }

    // The values of the enclosing lets, to see through them below.
    Halide::Internal::Scope<Halide::Expr> lets;

    Halide::Internal::Stmt visit(const Halide::Internal::LetStmt *op) override {
        Halide::Internal::ScopedBinding<Halide::Expr> bind(lets, op->name, expand(op->value));
        return IRMutator::visit(op);
    }

    Halide::Expr visit(const Halide::Internal::Let *op) override {
        Halide::Internal::ScopedBinding<Halide::Expr> bind(lets, op->name, expand(op->value));
        return IRMutator::visit(op);
    }

    // e with the enclosing lets' variables replaced by their values.
    Halide::Expr expand(const Halide::Expr &e) const {
        class Expand : public Halide::Internal::IRMutator {
        public:
            explicit Expand(const Halide::Internal::Scope<Halide::Expr> &lets) : lets(lets) {}

        private:
            using IRMutator::visit;
            const Halide::Internal::Scope<Halide::Expr> &lets;
            Halide::Expr visit(const Halide::Internal::Variable *op) override {
                return lets.contains(op->name) ? lets.get(op->name) : Halide::Expr(op);
            }
        } expander(lets);
        return expander.mutate(e);
    }

    // int(f(x)) for the rounding function f (floor_f32 or ceil_f32): x, else
    // undefined.
    Halide::Expr rounded_by(const Halide::Expr &index, const std::string &f) const {
        using namespace Halide::Internal;
        const Cast *c = index.as<Cast>();
        const Halide::Expr value = c ? expand(c->value) : Halide::Expr();
        const Call *r = value.defined() ? value.as<Call>() : nullptr;
        return r && r->name == f && r->args.size() == 1 ? r->args[0] : Halide::Expr();
    }

    // The ceiling neighbour read as floor + 1 where b = ceil(p) and a =
    // floor(p) of the same sampling point: they differ only where p is an
    // integer, where the ceiling's weight is 0 (axis_neighbours,
    // generators/gjp_algorithm.h: duplicated neighbours get w_cl = 0),
    // so floor + 1 where that weight w_b is not 0, else the floor again (as
    // Algorithm 1 reads it: a NaN voxel above the floor stays out of the ray);
    // floor + 1 lies in the line or in its zero spare floats. A compare and a
    // subtraction instead of a rounding and a conversion per vector of rows.
    Halide::Expr ceiling_as_next(const Halide::Expr &a, const Halide::Expr &b, const Halide::Expr &w_b) const {
        using namespace Halide;
        const Expr p_a = rounded_by(a, "floor_f32"), p_b = rounded_by(b, "ceil_f32");
        if (!p_a.defined() || !p_b.defined() || !Internal::equal(p_a, p_b)) return b;
        const int lanes = a.type().lanes();
        return a + select(w_b != Internal::Broadcast::make(0.0f, lanes), Internal::Broadcast::make(1, lanes),
                          Internal::Broadcast::make(0, lanes));
    }

    // A load at computed indices of lanes that gjp_line_pair takes.
    bool is_line_gather(const Halide::Internal::Load *op) const {
        const int lanes = op ? op->type.lanes() : 0;
        return op && op->name == line && inside && (lanes == 8 || lanes == 16) &&
               op->type.element_of() == Halide::Float(32) && !op->index.as<Halide::Internal::Ramp>() &&
               Halide::Internal::is_const_one(op->predicate);
    }

    // The line's address, `shift` floats on, as a vector of `lanes`.
    Halide::Expr line_origin(int lanes, const Halide::Expr &shift) const {
        using namespace Halide;
        Expr origin = reinterpret(UInt(64), Internal::Variable::make(Handle(), line));
        if (shift.defined()) origin += cast(UInt(64), cast(Int(64), shift) * 4);
        return Internal::Broadcast::make(origin, lanes);
    }

    // Both indices less one broadcast value (the line's min, which Halide
    // subtracts from every index): that value, and the indices without it,
    // so that it moves into the address once instead of two vector
    // subtractions per vector of rows.
    static Halide::Expr common_offset(Halide::Expr *a, Halide::Expr *b) {
        using namespace Halide::Internal;
        const Sub *sa = a->as<Sub>(), *sb = b->as<Sub>();
        const Broadcast *ka = sa ? sa->b.as<Broadcast>() : nullptr, *kb = sb ? sb->b.as<Broadcast>() : nullptr;
        if (!ka || !kb || !equal(ka->value, kb->value)) return Halide::Expr();
        *a = sa->a, *b = sb->a;
        return -ka->value;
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
        Expr at_a = mutate(la->index), at_b = mutate(lb->index);
        const Expr shift = common_offset(&at_a, &at_b);
        const Expr weight_b = mutate(w_b);
        at_b = ceiling_as_next(at_a, at_b, weight_b);
        return Internal::Call::make(
            type, "gjp_line_pair",
            {line_origin(type.lanes(), shift), at_a, mutate(w_a), at_b, minus ? -weight_b : weight_b},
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
