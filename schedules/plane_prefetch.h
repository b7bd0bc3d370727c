#pragma once
// Software prefetch of the volume lines a later sampling plane reads: a
// schedule decision for the column-shared form's gather schedule.
//
// Each sampling plane of a column makes its line from two volume lines along
// z (gjp_column_shared.h), a driving-axis stride away from the previous
// plane's: short streams at new places, which the hardware prefetcher does not
// see coming, so the line's loads wait on L2, L3 or memory. The hand-written
// kernel (tools/baselines/hand_simd.h) prefetches the volume lines of the
// plane 4 ahead; without it, it runs at 2.3x its time (S256, gjp bench
// --views 12, 2-core AMD EPYC Zen 5 VM, AVX-512: 2.20 -> 5.00 ms per
// projection), about the Halide gather schedule's time before this pass.
// With it, the same run: the gather schedule 6.2 -> 2.9-3.0 ms on AVX-512,
// 6.4 -> 4.6 on AVX2. 2, 8 and 16 planes ahead: 3.2-3.4 ms on AVX-512 (4 is
// the default, GeneratorParam prefetch_planes). prefetcht0 instead of
// Halide's prefetchnta: AVX2 4.48 -> 4.75 ms, AVX-512 the same (three
// alternating runs).
//
// Halide's own prefetch directive (Stage::prefetch) prefetches the box of
// the volume that bounds inference gives for the plane ahead; the in-plane
// neighbours are data (floors of the sampling point), so that box is the
// whole volume. This pass instead copies the line's production, with the
// plane index moved `planes` ahead (at most the loop's last plane), and
// turns every store in the copy into prefetches of the volume addresses it
// accesses: exactly the cache lines the plane ahead will read. Those are
// voxels of the bordered volume at any plane (the neighbours are clamped
// into it), and a prefetch never faults. Added by the generator
// (Pipeline::add_custom_lowering_pass) after Halide's lowering; a pipeline
// in which it finds no such production is left as it is.
//
// Only for volumes past prefetch_from_voxels: a small one stays in the
// caches, and its prefetches are pure work. 2-core AMD EPYC Zen 5 VM,
// AVX-512, gjp bench --scaling 64 --rounds 3 --views 36 --runs 9, five
// alternating runs of the gather schedule with and without them,
// 2026-12-25: S64 0.100-0.122 ms per projection with, 0.082-0.096 without
// (a fifth pair 0.138 against 0.150, in a slow minute); S128 undecided
// within noise (0.40-0.61 against 0.47-0.78), so the line lies between.
// With the condition built in, three alternating runs against the build
// before: S64 AVX-512 0.093-0.101 -> 0.072-0.077, AVX2 0.114-0.184 ->
// 0.103-0.135; S128 and S256 keep their prefetches (the 176^3 test volume of
// tests/test_axes_and_blocks.cpp takes that path).
//
// Tried the same way on the column-shared transpose (its two volume lines
// per plane are read, added to and written back): AVX-512 10.6 -> 10.1 ms,
// AVX2 11.2 -> 11.8, SSE4.1 14.2 -> 17.3 (S256, 12 views); it is bound by
// its rows' scalar scatter into the z line, not by the volume. Not used there.
#include <string>
#include <utility>
#include <vector>

#include "Halide.h"

namespace gjp {

class PrefetchPlanesAhead : public Halide::Internal::IRMutator {
public:
    // stage: the Func produced per sampling plane; buffer: the memory whose
    // accesses there are prefetched; plane: the sampling RDom's variable name
    // (its loop is named after it); planes: how far ahead.
    PrefetchPlanesAhead(std::string stage, std::string buffer, std::string plane, int planes)
        : stage(std::move(stage)), buffer(std::move(buffer)), plane(std::move(plane)), planes(planes) {}

    // Volumes of up to this many voxels (4 MiB of floats) go without.
    static constexpr int64_t prefetch_from_voxels = int64_t(1) << 20;

private:
    using IRMutator::visit;
    std::string stage, buffer, plane;
    int planes;

    // The buffer's voxels, from its extents (as the lowered pipeline names them).
    Halide::Expr voxels() const {
        using namespace Halide;
        Expr n = cast<int64_t>(Internal::Variable::make(Int(32), buffer + ".extent.0"));
        for (int d = 1; d < 3; d++)
            n = n * cast<int64_t>(Internal::Variable::make(Int(32), buffer + ".extent." + std::to_string(d)));
        return n;
    }
    std::vector<std::string> loops;  // the enclosing loops, innermost last
    std::vector<Halide::Expr> loop_ends;

    Halide::Internal::Stmt visit(const Halide::Internal::For *op) override {
        loops.push_back(op->name);
        loop_ends.push_back(op->min + op->extent);
        Halide::Internal::Stmt s = IRMutator::visit(op);
        loops.pop_back();
        loop_ends.pop_back();
        return s;
    }

    // Every store becomes the prefetches of the buffer's vectors it accesses
    // (the store's own address where it stores to the buffer, and the
    // buffer's loads in its value): one per vector (at its first lane; the
    // next vector's first lane is the next cache line for sixteen floats),
    // none for scalar accesses (a line's tail: at most a cache line per
    // plane left to the hardware).
    class StoresToPrefetches : public Halide::Internal::IRMutator {
    public:
        explicit StoresToPrefetches(const std::string &buffer) : buffer(buffer) {}
        int prefetches = 0;

    private:
        using IRMutator::visit;
        const std::string &buffer;

        Halide::Internal::Stmt visit(const Halide::Internal::Store *op) override {
            using namespace Halide;
            using namespace Halide::Internal;
            std::vector<Expr> at;
            auto add = [&](const std::string &name, const Expr &index) {
                const Ramp *r = index.as<Ramp>();
                if (name != buffer || !r || !is_const_one(r->stride)) return;
                for (const Expr &e : at)
                    if (equal(e, r->base)) return;
                at.push_back(r->base);
            };
            add(op->name, op->index);
            visit_with<Load>(op->value, [&](const Load *l) { add(l->name, l->index); });
            std::vector<Stmt> fetches;
            const Expr host = Variable::make(Handle(), buffer);
            for (const Expr &e : at)
                fetches.push_back(Evaluate::make(
                    Call::make(op->value.type().element_of(), Call::prefetch, {host, e, 1, 1}, Call::Intrinsic)));
            prefetches += int(fetches.size());
            return fetches.empty() ? Evaluate::make(0) : Block::make(fetches);
        }

        // (A free inside the copied work stays with the work itself.)
        Halide::Internal::Stmt visit(const Halide::Internal::Free *) override {
            return Halide::Internal::Evaluate::make(0);
        }

        template <typename Node, typename F>
        static void visit_with(const Halide::Expr &e, F f) {
            struct Finder : public Halide::Internal::IRVisitor {
                F &f;
                explicit Finder(F &f) : f(f) {}
                using IRVisitor::visit;
                void visit(const Node *op) override {
                    f(op);
                    IRVisitor::visit(op);
                }
            } finder(f);
            e.accept(&finder);
        }
    };

    Halide::Internal::Stmt visit(const Halide::Internal::ProducerConsumer *op) override {
        using namespace Halide;
        using namespace Halide::Internal;
        Stmt s = IRMutator::visit(op);
        // The stage's production directly inside a loop over the sampling
        // planes (the loop partitioning's versions of it renamed by suffixes).
        if (!op->is_producer || op->name != stage || loops.empty() || planes <= 0) return s;
        const std::string &loop = loops.back();
        if (loop.find("." + plane) == std::string::npos) return s;
        StoresToPrefetches to_prefetches(buffer);
        Stmt ahead = to_prefetches.mutate(op->body);
        if (to_prefetches.prefetches == 0) return s;
        // (The plane ahead kept within the loop, so that what the work reads
        // per plane stays inside its buffers.)
        const Expr last = loop_ends.back() - 1;
        ahead = simplify(substitute(loop, min(Variable::make(Int(32), loop) + planes, last), ahead));
        return Block::make(IfThenElse::make(voxels() > Expr(prefetch_from_voxels), ahead), s);
    }
};

}  // namespace gjp
