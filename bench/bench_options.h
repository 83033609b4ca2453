#pragma once
// Shared by the evaluation benchmarks: command-line values that several of them take.
#include <sstream>
#include <string>

#include "atlas/registration/register_surfaces.h"

namespace bench {

/// "--degrees 3,6,10": one registration level per degree, 80 steps each at most.
inline void set_degrees(atlas::registration::RegistrationOptions& ro, const std::string& list) {
  ro.degrees.clear();
  ro.max_iterations.clear();
  std::stringstream ss(list);
  std::string d;
  while (std::getline(ss, d, ',')) {
    ro.degrees.push_back(std::stoi(d));
    ro.max_iterations.push_back(80);
  }
}

}  // namespace bench
