#include "atlas/pipeline/options_json.h"

#include <nlohmann/json.hpp>
#include <set>
#include <utility>

#include "atlas/core/error.h"

namespace atlas::pipeline {
namespace {
using json = nlohmann::json;

// Every option struct lists its fields once, in fields(); a Writer visits them to build JSON,
// a Reader to read it back strictly (absent keys keep their defaults, a present key must have the
// right type, an unknown key is an error, messages name the key with its path: "path.levels[1].").

class Writer {
 public:
  json j = json::object();
  template <class T>
  void operator()(const char* key, T& x) {
    j[key] = x;
  }
  template <class E>
  void choice(const char* key, E& x, const std::vector<std::pair<E, const char*>>& names) {
    for (const auto& [value, name] : names)
      if (value == x) j[key] = name;
  }
  // a key written only when its value is not the default: options added after atlases stored
  // their strings leave those strings as they were, so the stored results are still reused
  template <class T>
  void opt(const char* key, T& x, const T& fallback) {
    if (x != fallback) j[key] = x;
  }
  // a key written always that strings stored before it existed lack: they were computed with
  // `before`, which the Reader gives an absent key (so an old task or record is not taken as
  // computed with today's default)
  template <class T>
  void since(const char* key, T& x, const T&) {
    j[key] = x;
  }
  template <class S>
  void sub(const char* key, S& s);
  template <class S>
  void list(const char* key, std::vector<S>& v);
};

class Reader {
 public:
  Reader(const json& j, std::string where) : j_(j), where_(std::move(where)) {
    if (!j_.is_object())
      throw InvalidArgument("options" + (where_.empty() ? std::string() : " '" + where_.substr(0, where_.size() - 1) + "'") +
                            ": expected a JSON object");
  }
  template <class T>
  void operator()(const char* key, T& x) {
    if (!j_.contains(key)) return;
    used_.insert(key);
    try {
      x = j_.at(key).get<T>();
    } catch (const json::exception&) {
      throw InvalidArgument("option '" + where_ + key + "': wrong type (" + std::string(j_.at(key).type_name()) + ")");
    }
  }
  template <class T>
  void opt(const char* key, T& x, const T&) {
    (*this)(key, x);
  }
  template <class T>
  void since(const char* key, T& x, const T& before) {
    if (!j_.contains(key)) x = before;
    (*this)(key, x);
  }
  template <class E>
  void choice(const char* key, E& x, const std::vector<std::pair<E, const char*>>& names) {
    std::string s;
    (*this)(key, s);
    if (s.empty()) return;
    std::string allowed;
    for (const auto& [value, name] : names) {
      if (s == name) {
        x = value;
        return;
      }
      allowed += (allowed.empty() ? "\"" : ", \"") + std::string(name) + "\"";
    }
    throw InvalidArgument("option '" + where_ + key + "': expected one of " + allowed + ", got \"" + s + "\"");
  }
  template <class S>
  void sub(const char* key, S& s);
  template <class S>
  void list(const char* key, std::vector<S>& v);
  std::string name(const char* key) const { return where_ + key; }
  void finish() const {
    for (auto it = j_.begin(); it != j_.end(); ++it)
      if (!used_.count(it.key())) throw InvalidArgument("unknown option '" + where_ + it.key() + "'");
  }

 private:
  const json& j_;
  std::string where_;
  std::set<std::string> used_;
};

// The feature term's weight only (its maps are data, rebuilt from the shapes), and written only
// when set: the options strings of plain registrations stay what they were, so the records that
// atlases stored before the feature term existed (distance matrices, means, queries, compared by
// their options string) are still recognised and reused.
void feature_weight(Writer& w, registration::RegistrationOptions& o) {
  if (o.features.weight != 0) w("feature_weight", o.features.weight);
}
void feature_weight(Reader& r, registration::RegistrationOptions& o) { r("feature_weight", o.features.weight); }

void check(Writer&, registration::RegistrationOptions&) {}
void check(Reader& r, registration::RegistrationOptions& o) {
  if (o.degrees.size() != o.max_iterations.size())
    throw InvalidArgument("options '" + r.name("degrees") + "' and '" + r.name("max_iterations") + "' need the same number of levels");
}

template <class V>
void fields(V& v, registration::RegistrationOptions& o) {
  v("degrees", o.degrees);
  v("max_iterations", o.max_iterations);
  v("coarse_factor", o.coarse_factor);
  v("rel_tol", o.rel_tol);
  v("kappa", o.kappa);
  v("armijo", o.armijo);
  v("min_jacobian", o.min_jacobian);
  // always written: a distance, log map or mean stored before the slide existed (its string has no
  // such key) was computed without it, and is recomputed rather than mixed with new results
  v("slide_on_floor", o.slide_on_floor);
  v("rotation_every", o.rotation_every);
  v("optimise_rotation", o.optimise_rotation);
  v("rotation_search", o.rotation_search);
  v.choice("gradient", o.gradient, {{registration::GradientForm::Discrete, "discrete"}, {registration::GradientForm::Continuum, "continuum"}});
  feature_weight(v, o);
  check(v, o);
}
template <class V>
void fields(V& v, geodesic::PathLevel& l) {
  v("steps", l.steps);
  v("degree", l.degree);
  v("coarse", l.coarse);
  v("max_iterations", l.max_iterations);
  v("precondition", l.precondition);
}
template <class V>
void fields(V& v, geodesic::PathOptions& o) {
  v.list("levels", o.levels);
  v("rel_tol", o.rel_tol);
  v.opt("pre_shape", o.pre_shape, geodesic::PathOptions{}.pre_shape);
}
template <class V>
void fields(V& v, shape_space::DistanceOptions& o) {
  v.sub("registration", o.registration);
  v.sub("path", o.path);
  v("symmetric", o.symmetric);
  // written always: distances stored before it existed chose on the coarse levels (0), so they
  // are not reused as if they had been computed this way, and a string without it reads as 0
  v.since("choice_iterations", o.choice_iterations, 0);
  long long landmarks = o.landmarks.rows();  // informative: the positions come from the atlas
  v("landmarks", landmarks);
}
template <class V>
void fields(V& v, shape_space::LogOptions& o) {
  v.sub("registration", o.registration);
  v.sub("path", o.path);
  v("register_shapes", o.register_shapes);
}
template <class V>
void fields(V& v, shape_space::ExpOptions& o) {
  v("steps", o.steps);
  v("degree", o.degree);
  v("newton_tolerance", o.newton_tolerance);
  v("max_newton", o.max_newton);
  v("max_cg", o.max_cg);
  v("length_tolerance", o.length_tolerance);
  v("max_shots", o.max_shots);
  const shape_space::ExpOptions d;
  v.opt("pre_shape", o.pre_shape, d.pre_shape);
  v.opt("stop_on_failed_step", o.stop_on_failed_step, d.stop_on_failed_step);
}
template <class V>
void fields(V& v, stats::KarcherOptions& o) {
  v.sub("log", o.log);
  v("max_iterations", o.max_iterations);
  v("tolerance", o.tolerance);
  v("step", o.step);
  v("max_halvings", o.max_halvings);
  v("exp_step", o.exp_step);
  v("parallel_shapes", o.parallel_shapes);
}
template <class V>
void fields(V& v, param::EmbedOptions& e) {
  v("area_weight", e.area_weight);
  v("level_sweeps", e.level_sweeps);
  v("level_growth", e.level_growth);
  v("working_size", e.working_size);
  v("final_sweeps", e.final_sweeps);
  v("landmark_level", e.landmark_level);
  v("landmark_stages", e.landmark_stages);
  const param::EmbedOptions d;
  v.opt("flow_sweeps", e.flow_sweeps, d.flow_sweeps);
  v.opt("flow_level", e.flow_level, d.flow_level);
  v.opt("force_flow", e.force_flow, d.force_flow);
  v.opt("force_untangle", e.force_untangle, d.force_untangle);
  v.opt("untangle_level", e.untangle_level, d.untangle_level);
  v.opt("untangle_relax_iterations", e.untangle_relax_iterations, d.untangle_relax_iterations);
  v.opt("start", e.start, d.start);
}
template <class V>
void fields(V& v, param::ParamOptions& o) {
  v.sub("embed", o.embed);
  v("fidelity", o.fidelity);
  v.opt("landmark_flow", o.landmark_flow, param::ParamOptions{}.landmark_flow);
  v.opt("embedding_starts", o.embedding_starts, param::ParamOptions{}.embedding_starts);
}

template <class S>
void Writer::sub(const char* key, S& s) {
  Writer w;
  fields(w, s);
  j[key] = std::move(w.j);
}
template <class S>
void Writer::list(const char* key, std::vector<S>& v) {
  json a = json::array();
  for (S& s : v) {
    Writer w;
    fields(w, s);
    a.push_back(std::move(w.j));
  }
  j[key] = std::move(a);
}
template <class S>
void Reader::sub(const char* key, S& s) {
  if (!j_.contains(key)) return;
  used_.insert(key);
  Reader r(j_.at(key), where_ + key + ".");
  fields(r, s);
  r.finish();
}
template <class S>
void Reader::list(const char* key, std::vector<S>& v) {
  if (!j_.contains(key)) return;
  used_.insert(key);
  const json& a = j_.at(key);
  if (!a.is_array() || a.empty()) throw InvalidArgument("option '" + where_ + key + "': expected a non-empty array");
  std::vector<S> out;
  for (size_t i = 0; i < a.size(); ++i) {
    S s = v.empty() ? S{} : v.back();  // unset keys of an element: the last default element's
    Reader r(a[i], where_ + key + "[" + std::to_string(i) + "].");
    fields(r, s);
    r.finish();
    out.push_back(s);
  }
  v = std::move(out);
}

template <class T>
std::string write(const T& o) {
  T copy = o;
  Writer w;
  fields(w, copy);
  return w.j.dump();
}

template <class T>
T read(const std::string& text) {
  json j;
  try {
    j = json::parse(text);
  } catch (const json::parse_error& e) {  // the position, not the parser's text (which echoes the bytes read)
    throw InvalidArgument("options: not valid JSON (syntax error at byte " + std::to_string(e.byte) + ")");
  } catch (const json::exception& e) {
    throw InvalidArgument(std::string("options: not valid JSON (") + e.what() + ")");
  }
  T o;
  Reader r(j, "");
  fields(r, o);
  r.finish();
  return o;
}

}  // namespace

std::string to_json(const registration::RegistrationOptions& o) { return write(o); }
std::string to_json(const geodesic::PathOptions& o) { return write(o); }
std::string to_json(const shape_space::DistanceOptions& o) { return write(o); }
std::string to_json(const shape_space::LogOptions& o) { return write(o); }
std::string to_json(const shape_space::ExpOptions& o) { return write(o); }
std::string to_json(const param::ParamOptions& o) { return write(o); }
std::string to_json(const stats::KarcherOptions& o) { return write(o); }

registration::RegistrationOptions registration_options_from_json(const std::string& t) { return read<registration::RegistrationOptions>(t); }
geodesic::PathOptions path_options_from_json(const std::string& t) { return read<geodesic::PathOptions>(t); }
shape_space::DistanceOptions distance_options_from_json(const std::string& t) { return read<shape_space::DistanceOptions>(t); }
shape_space::LogOptions log_options_from_json(const std::string& t) { return read<shape_space::LogOptions>(t); }
shape_space::ExpOptions exp_options_from_json(const std::string& t) { return read<shape_space::ExpOptions>(t); }
param::ParamOptions param_options_from_json(const std::string& t) { return read<param::ParamOptions>(t); }
stats::KarcherOptions karcher_options_from_json(const std::string& t) { return read<stats::KarcherOptions>(t); }

}  // namespace atlas::pipeline
