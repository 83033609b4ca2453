#pragma once
// Shared by `atlas param` and `atlas add`: a mesh read, checked, safely repaired when it needs it
// (landmark ids remapped), with its landmarks; and the printed parameterisation report.
#include <map>
#include <string>

#include "atlas/landmarks/landmark_set.h"
#include "atlas/mesh/tri_mesh.h"
#include "atlas/param/parameterise_shape.h"

namespace atlas::app {

struct LoadedMesh {
  mesh::TriMesh mesh;                 // closed genus 0 after repair
  landmarks::LandmarkSet landmarks;   // ids into `mesh` (empty when no file was given)
  std::map<std::string, double> repair;  // repair_* counts (empty when none was needed)
  std::string repair_note;            // "" or what was repaired
};

/// @throws IoError naming the file when it cannot be read, is not usable (not closed genus 0 even
///         after the safe repairs, with the reason) or its landmarks are bad.
LoadedMesh load_mesh(const std::string& path, const std::string& landmark_file, int max_hole);

/// One-paragraph report of a parameterisation (times, flips, distortion, fidelity).
void print_param_report(const std::string& what, int vertices, const param::ParamResult& r);

}  // namespace atlas::app
