// The relative l2 error of a volume against a reference.
#include <cmath>

#include "gjp/error.h"
#include "gjp/reconstruction.h"

namespace gjp {

double relative_l2(const Volume &reference, const Volume &test, const std::vector<uint8_t> &mask) {
    if (reference.shape != test.shape || reference.data.size() != test.data.size())
        throw Error("cannot compare volumes of different shapes");
    if (!mask.empty() && mask.size() != reference.data.size()) throw Error("the mask does not match the volume");
    double num = 0.0, den = 0.0;
    for (size_t i = 0; i < reference.data.size(); i++) {
        if (!mask.empty() && !mask[i]) continue;
        const double d = double(test.data[i]) - double(reference.data[i]);
        num += d * d;
        den += double(reference.data[i]) * double(reference.data[i]);
    }
    if (den == 0.0) throw Error("the reference volume is zero where it is compared");
    return std::sqrt(num / den);
}

}  // namespace gjp
