#pragma once
/// The atlas-level workflow: shapes into an atlas (read, check, repair, parameterise, normalise,
/// store, commit), and registrations and geodesics between stored shapes (read, compute, store).
/// The `atlas` commands are thin wrappers over these; a config runner or a Python binding calls
/// the same functions. Each writes through io::AtlasWriter, so every commit is atomic and a
/// second writer fails at once with io::AtlasBusy.
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "atlas/atlas_io/atlas_file.h"
#include "atlas/param/parameterise_shape.h"
#include "atlas/pipeline/mesh_input.h"
#include "atlas/shape_space/pre_shape.h"
#include "atlas/shape_space/shape_distance.h"

namespace atlas::pipeline {

/// One shape to add: mesh file, landmark file, class label and name ("" = the file stem).
struct AddItem {
  std::string mesh, landmarks, label, name;
};

/// Read a list file: one shape per line, `MESH LANDMARKS [LABEL [NAME]]`; `#` starts a comment;
/// relative paths are relative to the list's folder; LANDMARKS `-` = none (AddOptions::template_mesh). @throws IoError naming the file and line.
std::vector<AddItem> read_add_list(const std::string& path);

/// The most typical of the items (landmarks/typical_shape.h: the medoid of their landmarks'
/// geodesic distances in sqrt(area)), the shape to set a collection's layout. Only items with a
/// landmark file that read (checked and repaired as by add_shapes) with at least 2 landmarks, as
/// many as the first such item, take part; the others are left out here (add_shapes reports them
/// in their turn). Cost: each such mesh read once and n Dijkstras on it.
struct TypicalItem {
  int index = -1;           ///< into the items; -1 when fewer than `min_items` take part
  int considered = 0;       ///< items that took part
  double spread = 0;        ///< the chosen item's spread
  double first_spread = 0;  ///< the spread of the first item that took part (for comparison)
};
/// @param progress  if set, called after each item is looked at with (items done, items in all)
TypicalItem typical_item(const std::vector<AddItem>& items, const MeshInputOptions& input = {}, int min_items = 3,
                         const std::function<void(int, int)>& progress = {});

struct AddOptions {
  MeshInputOptions input;
  param::ParamOptions param;
  bool parameterise = true;  ///< false: store the meshes only
  int batch = 1;             ///< commit after this many shapes (each commit appends them to the journal)
  /// The template mode (auto_landmarks.h): a shape without a landmark file gets the landmarks of
  /// the template (this mesh with that landmark file) carried to it by matching; the template's own
  /// mesh keeps its file. The template is read and checked at the start (a bad one is an IoError
  /// before any work) and prepared (its spectrum) only when a new shape needs it. "" = off.
  std::string template_mesh, template_landmarks;
  /// When the atlas has no landmark layout yet: the most typical of the new shapes that have
  /// landmark files (landmarks/typical_shape.h, the medoid of their landmark-to-landmark geodesic
  /// distances; at least 3 such shapes; typical_item) is added first, so that it sets the layout;
  /// the others keep their order (AddEvent::LayoutChosen says which). Reads those meshes once more.
  /// false: the first shape with landmarks sets it.
  bool typical_layout = false;
  /// Where the atlas already holds parameterised shapes, take the embedding's area weight and/or
  /// its number of starts from them instead of from `param` (atlas_param_options: the first such
  /// shape's quality figures; absent figures mean area weight 2 and one start, what was done
  /// before they were recorded), so later shapes are parameterised like the earlier ones.
  /// `atlas add` sets each unless its flag (--area-weight, --embedding-starts) is given. An atlas
  /// without parameterised shapes takes `param` as it is.
  bool area_weight_from_atlas = false;
  bool embedding_starts_from_atlas = false;
};

/// What add_shapes reports as it goes (called from the calling thread, in order).
struct AddEvent {
  /// LayoutKept: typical_layout was asked for, but the atlas has a landmark layout already, which
  /// the new shapes keep (no item; `message` says so, before any shape is added)
  enum class Kind { ChoosingLayout, Skipped, LayoutChosen, TemplatePrepared, Repaired, LandmarksCarried, Parameterised, Added, Failed, LayoutKept };
  Kind kind = Kind::Added;
  const AddItem* item = nullptr;
  std::string id;       ///< Skipped: the shape already present; Added: the new id
  std::string message;  ///< Repaired: what the repair did; LayoutChosen, LayoutKept, TemplatePrepared, LandmarksCarried: what was done; Failed: the error (names the file)
  const param::ParamResult* param = nullptr;  ///< Parameterised
  int vertices = 0;     ///< Parameterised: the mesh's vertices
  int done = 0, total = 0;  ///< ChoosingLayout (typical_layout's pre-pass, before any shape is added): items read so far, of total
  double seconds = 0;   ///< Added: time for this shape, its commit included
};

struct AddSummary {
  int added = 0, skipped = 0, failed = 0;
};

/// Add shapes to an existing atlas. A file already present (same SHA-256) is skipped, so an
/// interrupted run is resumed by running it again. A shape whose mesh, landmarks or
/// parameterisation fails is reported (AddEvent::Failed) and skipped; the others go on. The first
/// parameterised shape with landmarks fixes the collection's standard landmark positions (and
/// its left/right pairs); every later shape's landmarks must have the same names and pairs and are
/// sent to those positions. Everything finished is committed (every `batch` shapes and at the end).
/// @throws IoError / AtlasBusy for the atlas itself (missing, not an atlas, in use).
AddSummary add_shapes(const std::string& atlas, const std::vector<AddItem>& items, const AddOptions& opts = {},
                      const std::function<void(const AddEvent&)>& on_event = {});

/// The id of a shape given by id or by name (an id first). @throws IoError naming the atlas when
/// there is none, or when several shapes have that name (names need not be unique).
std::string resolve_shape(const io::AtlasReader& atlas, const std::string& id_or_name);

/// True for a name of the form of a shape id ('s' and 6 digits): such a name could never be found
/// by name (resolve_shape takes an id first), so add_shapes refuses it.
bool has_shape_id_form(const std::string& name);
/// Why `name` cannot name a shape, as the end of a message ("has the form of a shape id ...:
/// choose another"), or "" when it can. The one wording of add_shapes, `atlas add --name` and the
/// study config's `name`.
std::string shape_name_problem(const std::string& name);

/// A parameterised shape of an atlas as a pre-shape: its grid surface with the atlas's standard
/// landmark positions. @param grid  shared by the pre-shapes of one atlas (made when null)
/// @throws IoError (no such shape, not parameterised).
shape_space::PreShape load_pre_shape(const io::AtlasReader& atlas, const std::string& id,
                                     std::shared_ptr<const sphere::Grid> grid = nullptr);

/// Register shape `moving` onto shape `fixed` (ids or names) and store the result (rotation,
/// gamma, energy trace, status, options as JSON) under /registrations/FIXED__MOVING.
/// feature_weight > 0 adds the landmark-distance feature term (pipeline/feature_maps.h) built from
/// the two shapes' stored meshes, landmarks and embeddings: the registration for dense
/// correspondence between poses (docs/evaluation.md); 0 = the q-map energy alone.
/// @throws IoError also when the feature term is asked for and a shape has no landmarks or no
///         stored embedding.
struct StoredRegistration {
  std::string fixed, moving;  ///< ids
  registration::RegistrationResult result;
  double energy_before = 0;   ///< E at the identity with the best rotation (registration::rigid_energy)
  sphere::Grid grid;
  Points fixed_surface;       ///< for exports
};
StoredRegistration register_in_atlas(const std::string& atlas, const std::string& fixed, const std::string& moving,
                                     const registration::RegistrationOptions& opts = {}, double feature_weight = 0);

/// The shape distance and geodesic between shapes `a` and `b` (ids or names), stored under
/// /geodesics/A__B (length, shooting vectors, options as JSON; the T+1 surfaces with store_path).
struct StoredGeodesic {
  std::string a, b;  ///< ids
  shape_space::DistanceResult result;
  sphere::Grid grid;
};
StoredGeodesic geodesic_in_atlas(const std::string& atlas, const std::string& a, const std::string& b,
                                 const shape_space::DistanceOptions& opts = {}, bool store_path = false);

}  // namespace atlas::pipeline
