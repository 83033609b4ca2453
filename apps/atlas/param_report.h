#pragma once
// The printed parameterisation report of `atlas param` and `atlas add`.
#include <string>

#include "atlas/param/parameterise_shape.h"

namespace atlas::app {

/// One paragraph: times, flips, distortion, fidelity, landmark error.
void print_param_report(const std::string& what, int vertices, const param::ParamResult& r);

}  // namespace atlas::app
