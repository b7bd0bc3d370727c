#pragma once
// A GeneratorParam with a range that holds however it is set. Halide 14's
// GenGen sets values from the command line through the untyped setter, which
// skips GeneratorParam's own range check (vector_width=999 was accepted), so
// each generator checks its bounded parameters once, before it builds
// anything: require_in_range(vector_width, tile_rows, ...).
#include "Halide.h"

namespace gjp {

template <typename T>
class BoundedParam : public Halide::GeneratorParam<T> {
public:
    BoundedParam(const std::string &name, const T &value, const T &lowest, const T &highest)
        : Halide::GeneratorParam<T>(name, value, lowest, highest), lowest_(lowest), highest_(highest) {}
    void require_in_range() const {
        const T v = this->value();
        _halide_user_assert(v >= lowest_ && v <= highest_)
            << this->name() << "=" << v << " lies outside its range " << lowest_ << " .. " << highest_;
    }

private:
    T lowest_, highest_;
};

template <typename... Params>
void require_in_range(const Params &...params) {
    (params.require_in_range(), ...);
}

}  // namespace gjp
