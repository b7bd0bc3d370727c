#pragma once
// Every failure the runtime reports to a user is a gjp::Error whose message
// names the problem (the file, the flag, the value) in plain words.
#include <stdexcept>
#include <string>

namespace gjp {

struct Error : std::runtime_error {
    using std::runtime_error::runtime_error;
};

}  // namespace gjp
