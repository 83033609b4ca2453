// Uses three modules with private dependencies (OpenMP, HDF5) through the installed package.
#include <atlas/atlas_io/atlas_file.h>
#include <atlas/qmap/surface.h>
#include <atlas/synth/shapes.h>

#include <cmath>
#include <cstdio>

int main() {
  const atlas::sphere::Grid g(48, 96);
  const double area = atlas::qmap::surface_area(g, atlas::synth::sample_grid(g, atlas::synth::ellipsoid(1, 2, 3)));
  const double exact = atlas::synth::ellipsoid_area(1, 2, 3);
  atlas::io::AtlasWriter::create("consumer.h5", g, true);
  const int nodes = atlas::io::AtlasReader("consumer.h5").grid().size();
  std::printf("ellipsoid area %.4f (closed form %.4f); atlas with %d grid nodes\n", area, exact, nodes);
  return std::abs(area - exact) < 0.01 * exact && nodes == g.size() ? 0 : 1;
}
