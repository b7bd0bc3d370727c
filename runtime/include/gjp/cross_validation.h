#pragma once
// Agreement of two projection stacks computed from the same inputs.
#include <string>
#include <vector>

#include "arrays.h"

namespace gjp {

struct Agreement {
    double max_abs = 0.0;                                   // max |test - reference|
    double rel_l2 = 0.0;                                    // ||test - reference|| / ||reference||
    int64_t worst_angle = 0, worst_row = 0, worst_col = 0;  // where max_abs is
    double tolerance = 0.0;                                 // on rel_l2
    bool pass = false;                                      // rel_l2 <= tolerance and no NaN
    std::string summary() const;
};

// Throws Error if the shapes differ.
Agreement compare(const Projections &reference, const Projections &test, double tolerance);
// The same for volumes (backprojections): worst_angle, worst_row, worst_col
// are then z, y, x.
Agreement compare(const Volume &reference, const Volume &test, double tolerance);

// The relative l2 error ||test - reference|| / ||reference|| of each
// projection and of the whole stack (0 where both are zero, Inf where only
// the reference is): error against angle. Throws Error if the shapes differ.
struct ProjectionErrors {
    std::vector<double> per_projection;
    double stack = 0.0;
};
ProjectionErrors projection_errors(const Projections &reference, const Projections &test);

}  // namespace gjp
