#pragma once
/// A study: one description (usually a YAML config read by `atlas run`, docs/config.md) of an
/// atlas, its shapes and the stages to run on it, and the runner that runs them in order:
///   validate     every mesh and landmark file (shapes and queries) is read and checked before any work
///   parameterise the shapes go into the atlas (created with the study's grid when missing)
///   mean         Karcher means: one per class (named after the class) and `all` over every shape
///   pca          tangent PCA at the mean `all` (or the one named in pca_mean)
///   distances    the pairwise distance matrix of every shape
///   classify     leave-one-out k-NN on the matrix (reported, not stored)
///   query        new meshes (not added as shapes): the k nearest shapes, the k-NN class and the
///                nearest class mean of each (pipeline::query_in_atlas; stored as /queries/NAME)
///   symmetry     asymmetry and symmetrised shape of every shape (stored)
///   report       the chosen geodesics (stored with their paths), then index.html and PNG
///                figures (report/study_report.h)
/// Re-running resumes: every stage reuses what the atlas holds. Shapes are known by the SHA-256
/// of their mesh file (add_shapes); a mean is recomputed only when its shapes or its options
/// (stored as JSON with it) differ; the PCA model when its mean was recomputed or its mean or
/// number of modes differ; distances reuse every stored pair computed with the same options;
/// a query is reused while its mesh and landmark files (SHA-256), its options, the candidate
/// shapes and the class means are unchanged (pipeline::query_inputs); symmetry skips shapes that
/// have a stored analysis. So a changed option invalidates exactly what was computed with it.
/// Errors: IoError / InvalidArgument from the stages; AtlasBusy.
#include <functional>
#include <map>
#include <string>
#include <vector>

#include "atlas/pipeline/atlas_workflow.h"
#include "atlas/pipeline/retrieval_workflow.h"
#include "atlas/report/study_report.h"
#include "atlas/stats/karcher_mean.h"

namespace atlas::study {

/// The stages in the order they run.
const std::vector<std::string>& stage_names();

struct StudyConfig {
  std::string source;                       ///< where it was read from (for messages)
  std::string atlas;                        ///< the atlas file
  int n_theta = 72, n_phi = 144;            ///< grid of a new atlas
  std::vector<pipeline::AddItem> shapes;    ///< mesh, landmarks, label, name
  std::vector<std::string> stages;          ///< a subset of stage_names(), run in their order
  pipeline::AddOptions add;                 ///< with the template mode (`auto_landmarks`, docs/config.md)
  bool mean_per_class = true;               ///< a mean per class (and `all`)
  stats::KarcherOptions mean;
  std::string pca_mean = "all";
  int pca_modes = 5;
  int distances_batch = 8;
  std::vector<int> classify_k = {1, 3};
  std::vector<pipeline::QueryItem> queries;  ///< new meshes for the query stage (names unique)
  pipeline::QueryOptions query;
  std::string report_dir = "report";
  /// geodesics shown in the report (ids or names; computed with their path when the atlas has
  /// none): empty = one between the first shapes of the first two classes
  std::vector<std::pair<std::string, std::string>> geodesics;
  report::ReportOptions report;
};

/// What the runner reports: a stage starting or ending, progress within it, or a note.
struct StudyEvent {
  enum class Kind { StageStart, Progress, Note, StageEnd };
  Kind kind = Kind::Note;
  std::string stage, message;
  int done = 0, total = 0;  ///< Progress
  bool detail = false;      ///< a note for --verbose only
};

struct StudyResult {
  std::map<std::string, int> computed;  ///< per stage: entries computed by this run (0: all reused)
  std::map<std::string, int> reused;    ///< per stage: entries found in the atlas
  /// per stage: entries that failed and were left out (meshes that could not be parameterised,
  /// queries, shapes whose symmetry failed); the run goes on without them
  std::map<std::string, int> failed;
  std::map<std::string, double> seconds;
  std::string report_index;             ///< index.html when the report stage ran
  int figures = 0;                      ///< PNGs it wrote
  std::vector<pipeline::StoredQuery> queries;  ///< the query stage's results (computed or reused), in config order
};

/// Runs the stages. @throws as the stages do; a stage that throws stops the run (what was
/// committed before stays).
StudyResult run_study(const StudyConfig& config, const std::function<void(const StudyEvent&)>& on_event = {});

}  // namespace atlas::study
