// `sphfem score`: another code's results for a shipped case, scored with the metrics compare uses
// for our own runs (issue 16 item 1; formats and worked example: docs/outputs.md "External results").
//
// Input: a particle series with ids that persist over time and a frame at t = 0 (the reference
// positions X), read from a .pvd collection of .vtu/.vtp files, single .vtu/.vtp files carrying a
// TimeValue field, or one CSV (time_s,id,x_m,y_m,z_m[,scalar fields...]). Frames are put in id order.
//
// Against the reference run (a sphfem run directory: its case.resolved.toml, fem/ for solids, sph/
// for the dam break), at the compare times of the case (compare/tolerances.h, else T/3, 2T/3, T):
//   centreline   the particles grouped into cross-section layers by reference axial coordinate,
//                bins of width d (the cloud's mean spacing, (body volume / N)^(1/3)) centred on
//                X_min + k d; each layer's point is its particles' centroid, at s = the members'
//                mean X[axis]; distance to the FE centreline (compare/centreline.h) at those s.
//   tip history  the cloud's centreline extrapolated linearly from its last two layers to the top
//                face s = L (the FE tip node is the axis node of that face), minus the same at t = 0;
//                against the FE history as compare/case_metrics.h does.
//   positions    |x_i - x_FE(X_i)|, the FE current position interpolated at the particle's reference
//                position (compare/mesh_interpolator.h), L2 (volume-weighted) and Linf relative to the
//                FE displacement norms: the deformed-shape distance, at every compare time.
//   fields       every point array the cloud shares with the FE output, FE interpolated at X_i.
//   Taylor bar   final length, impact radius (lip), max equivalent plastic strain when given.
//   dam break    surge front Z/a = (max_i x_i - x0)/a against Martin & Moyce (1952), the RMS over
//                the experimental points with Z/a < 4, as reports/fluids.py does for our runs;
//                frames up to the case's end time, none further apart than its output.vtu_interval
//                (the front is interpolated linearly between frames).
// Half-spacing bias: particle centres of most codes sit about d/2 inside the body surface, while our
// nodes lie on it. The offset is measured on the t = 0 frame against the case geometry, delta =
// (surface coordinate) - (outermost particle centre), and added back with the material stretch at
// that surface: axial ends delta_top + delta_face * lambda_a with lambda_a = (r_face0 / r_face)^2
// (plastic incompressibility at the impact face), radius r_face * R / r_face0 (the hoop stretch of
// the rim), the dam-break front + delta (a free front keeps its particles' spacing in x to first
// order). Raw and corrected values are both reported, with the correction as its own uncertainty.
#pragma once

#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "compare/series.h"

namespace sphfem::compare {

/// A bad or partial result set (exit 2): the message says what was expected.
class ScoreInputError : public CompareError {
 public:
  using CompareError::CompareError;
};

/// The frames of a result set, each in ascending id order, frame 0 at t = 0.
struct ParticleSeries {
  std::string source;
  std::vector<Frame> frames;
  std::size_t nearest(double t) const;
};

/// Reads RESULTS (one .pvd, one .csv, or .vtu/.vtp files with a TimeValue field). `id_array`: the
/// point array holding persistent ids ("" tries node_id, id, particle_id, ids). Throws
/// ScoreInputError on missing ids, ids that change between frames, NaN/inf, no frame at t = 0.
ParticleSeries read_particle_series(const std::vector<std::string>& files, const std::string& id_array = "");

struct ScoreOptions {
  std::string reference_dir;  ///< a sphfem run directory of the same case (case.resolved.toml)
  std::string reference_solver = "fem";  ///< its solver folder (tests score against our SPH run)
  std::string label = "external";
  std::vector<double> times;  ///< default: the case's compare times
  int axis = 1;
};

/// Scores `series` against the reference run; returns score.json (schema sphfem-score/1). Throws
/// ScoreInputError when the series does not fit the case (axis, units, missing times).
nlohmann::json score_series(const ParticleSeries& series, const ScoreOptions& options);

/// Writes score.json and the CSV tables (centrelines.csv, tip_history.csv, surge_front.csv) to DIR.
void write_score(const nlohmann::json& score, const std::string& dir);

}  // namespace sphfem::compare

namespace sphfem::compare {

/// A synthetic external result set (tests, the report's worked example): the run's series `pvd`
/// resampled on a cell-centred lattice of its spacing `h` (points half a spacing inside the body's
/// faces), each point moved by a uniform random offset in [-jitter h, jitter h]^dim (seed fixed),
/// positions and scalar point arrays interpolated from the run's mesh (compare/mesh_interpolator.h).
ParticleSeries resample_run(const std::string& pvd, double h, double jitter, unsigned seed);

/// The fluid analogue (a run without a mesh, e.g. the dam break): our run's fluid particles (the
/// `kind` array 0; wall particles dropped), each carried with a fixed uniform random offset in
/// [-jitter h, jitter h]^dim (seed fixed): the cloud X_i + e_i moved by our particles' displacements,
/// so any extreme coordinate (the surge front) differs from ours by at most jitter h.
ParticleSeries jitter_particles(const std::string& pvd, double h, double jitter, unsigned seed);

/// Writes `s` as FORMAT in DIR: "vtu" / "vtp" (DIR/particles.pvd + one file per frame, ids in the
/// `id` array, the frame's time also as the field array TimeValue) or "csv" (DIR/particles.csv). Returns the path to give sphfem score.
std::string write_particle_series(const ParticleSeries& s, const std::string& dir, const std::string& format);

}  // namespace sphfem::compare
