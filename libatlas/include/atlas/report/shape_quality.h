#pragma once
/// The per-shape quality figures of an atlas, worst first (the study report's table): for each
/// shape, from what the atlas holds,
///  - its distance to its class mean: the first of the stored mean named after its label, the
///    mean `all` and (when the atlas holds one mean only) that mean, that includes the shape,
///  - the final energy of its stored registration onto that mean (/registrations/mean:NAME__ID,
///    written by the mean),
///  - the minimum Jacobian of that registration's re-parameterisation gamma:
///    sphere::min_jacobian, the smallest (mapped signed area) / (area) over the cells of the grid
///    mesh. 1 for the identity and for rotations of S^2; <= 0 where gamma folds (it is then no
///    diffeomorphism); registration never accepts a step below its floor
///    (RegistrationOptions::min_jacobian, 0.05),
///  - the parameterisation's figures stored with the shape (flips, distortion, fidelity).
/// Order, worst first: shapes with a minimum Jacobian below kLowJacobian (folded or near a fold),
/// smallest first; then the others by distance to their class mean, largest first; then shapes
/// without a distance, in atlas order. Cost: one read of each shape and of each registration onto
/// a mean, O(#N) per shape.
#include <limits>
#include <map>
#include <string>
#include <vector>

#include "atlas/atlas_io/atlas_file.h"

namespace atlas::report {

/// Twice registration's acceptance floor: a gamma whose cells shrink this much somewhere is at or
/// near a fold, so its shape is listed first whatever its distance.
inline constexpr double kLowJacobian = 0.1;

struct ShapeQuality {
  std::string id, name, label;
  std::string mean;  ///< the mean it is compared with ("" when none)
  double to_mean = std::numeric_limits<double>::quiet_NaN();       ///< d(mean, shape); NaN: none
  double energy = std::numeric_limits<double>::quiet_NaN();        ///< final registration energy; NaN: none
  double min_jacobian = std::numeric_limits<double>::quiet_NaN();  ///< of its gamma; NaN: no registration
  std::map<std::string, double> figures;                           ///< the shape's stored quality figures
  bool low_jacobian() const { return min_jacobian < kLowJacobian; }  ///< false for NaN
};

/// Every shape of the atlas, worst first (see the file comment). @throws IoError (the atlas).
std::vector<ShapeQuality> shape_quality(const io::AtlasReader& atlas);

}  // namespace atlas::report
