#pragma once
// A synthetic creature written as an input file pair, as a user would give it to `atlas add`:
// DIR/NAME.off (the creature meshed at icosphere level `subdivisions`) and DIR/NAME.txt (its
// landmark vertices with names, then its left/right `pair` lines). Returns the add item.
#include <fstream>
#include <string>

#include "atlas/mesh/mesh_io.h"
#include "atlas/pipeline/atlas_workflow.h"
#include "atlas/synth/shapes.h"

namespace atlas::test {

inline pipeline::AddItem write_creature_files(const std::string& dir, const std::string& name,
                                              const synth::CreatureOptions& o, int subdivisions,
                                              const std::string& label, const std::string& item_name = "") {
  const auto shape = synth::creature(o);
  const auto sm = synth::sample_mesh(shape, subdivisions);
  mesh::write_mesh(dir + "/" + name + ".off", sm.mesh);
  std::ofstream lm(dir + "/" + name + ".txt");
  for (size_t k = 0; k < sm.landmark_vertices.size(); ++k) lm << sm.landmark_vertices[k] << " # " << shape.landmark_names[k] << "\n";
  for (auto [a, b] : shape.mirror_pairs) lm << "pair " << shape.landmark_names[a] << " " << shape.landmark_names[b] << "\n";
  return {dir + "/" + name + ".off", dir + "/" + name + ".txt", label, item_name};
}

}  // namespace atlas::test
