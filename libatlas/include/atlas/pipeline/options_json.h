#pragma once
/// Option structs to and from JSON text, so that the exact options of every stored result can be
/// recorded (the atlas's `options` attributes) and read back, and a config can set them. Every key
/// of a struct is written, except those added after atlases had stored their strings, which are
/// written only when they differ from their defaults, so that the strings the atlas compares to
/// reuse results are unchanged for default options: a registration's `feature_weight`, a path's
/// and an exp map's `pre_shape`, the exp map's `stop_on_failed_step`, the parameterisation's
/// `landmark_flow` and the embedding's flow and untangling settings (`flow_sweeps`, `flow_level`,
/// `force_flow`, `force_untangle`, `untangle_level`, `untangle_relax_iterations`). Callbacks and
/// landmark data (mirror pairs) are not options and are not written;
/// on reading, absent keys keep their defaults and an unknown key, a
/// wrong type or a bad value is an error naming the key. JSON stays inside the library
/// (nlohmann/json in the .cpp).
#include <string>

#include "atlas/geodesic/path_straightening.h"
#include "atlas/param/parameterise_shape.h"
#include "atlas/registration/register_surfaces.h"
#include "atlas/shape_space/exp_map.h"
#include "atlas/shape_space/log_map.h"
#include "atlas/shape_space/shape_distance.h"
#include "atlas/stats/karcher_mean.h"

namespace atlas::pipeline {

std::string to_json(const registration::RegistrationOptions& o);
std::string to_json(const geodesic::PathOptions& o);
/// registration, path, symmetric and the number of standard landmarks (positions are not written).
std::string to_json(const shape_space::DistanceOptions& o);
std::string to_json(const shape_space::LogOptions& o);
std::string to_json(const shape_space::ExpOptions& o);
/// The embedding's options (area weight, sweeps, landmark level and stages) and fidelity.
std::string to_json(const param::ParamOptions& o);
/// The Karcher mean's log options, iteration limits, tolerance and step rule.
std::string to_json(const stats::KarcherOptions& o);

/// @throws InvalidArgument naming the key and the problem (unknown key, wrong type, bad value, not JSON).
registration::RegistrationOptions registration_options_from_json(const std::string& json);
geodesic::PathOptions path_options_from_json(const std::string& json);
shape_space::DistanceOptions distance_options_from_json(const std::string& json);
shape_space::LogOptions log_options_from_json(const std::string& json);
shape_space::ExpOptions exp_options_from_json(const std::string& json);
param::ParamOptions param_options_from_json(const std::string& json);
stats::KarcherOptions karcher_options_from_json(const std::string& json);

}  // namespace atlas::pipeline
