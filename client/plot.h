#pragma once
/// Plots of a planned trajectory for the `cellpath` client, written without any plotting
/// library: one SVG of stacked panels (tip path with corner blends and a zoom on the worst
/// corner; feed; joint positions, velocities and accelerations; deviation against the
/// tolerance), events shaded in every time panel and marked on the tip path. An HTML page
/// holds the same SVG inline and a table of the events; it loads nothing from elsewhere.
///
/// Units are the API's (DESIGN.md): mm, deg, s, mm/s, deg/s, deg/s². The input is plain
/// data, already in those units, so the client can fill it from the wire or from core.
///
/// Long programs are decimated for drawing (min and max per pixel column in time, a minimum
/// pixel step along the path), so the output stays bounded (under 2 MB) whatever
/// the number of samples. Non-finite values are skipped; no "nan" reaches the output.

#include <array>
#include <cstddef>
#include <string>
#include <vector>

#include "absl/status/status.h"

namespace cellpath::client {

inline constexpr int kPlotJoints = 6;

/// One trajectory sample, in the API's units.
struct PlotSample {
  double t_s = 0;  ///< time from the start [s]
  std::array<double, kPlotJoints> joint_positions_deg{};
  std::array<double, kPlotJoints> joint_velocities_deg_per_s{};
  std::array<double, kPlotJoints> joint_accelerations_deg_per_s2{};
  double x_mm = 0, y_mm = 0, z_mm = 0;  ///< tip position, same frame as commanded_points_mm
  double feed_mm_per_s = 0;             ///< tip speed
  double programmed_feed_mm_per_s = 0;  ///< the move's programmed feed (0: unknown)
  double deviation_mm = 0;              ///< tip distance from the commanded polyline
  int move = 0;                         ///< toolpath move (row) the sample belongs to
  bool in_blend = false;                ///< inside a corner blend
};

/// One validation event: a time span with a kind and a severity.
struct PlotEvent {
  std::string kind;      ///< e.g. "velocity_limit", "collision" (README's event kinds)
  std::string severity;  ///< "error" or "warning" (anything else is drawn as a warning)
  double start_s = 0, end_s = 0;
  int move = 0;         ///< toolpath move that caused it
  int source_line = 0;  ///< its line in the toolpath file (0: unknown)
  std::string message;
};

/// Everything a plot shows.
struct PlotData {
  std::string title;
  /// Names of the six joints; missing or empty names are drawn as J1…J6.
  std::vector<std::string> joint_names;
  /// Per joint [deg/s] and [deg/s²]. When all six are > 0 the velocity and acceleration
  /// panels show percent of the limit; otherwise absolute values with the known limits as
  /// dashed lines.
  std::array<double, kPlotJoints> velocity_limits_deg_per_s{};
  std::array<double, kPlotJoints> acceleration_limits_deg_per_s2{};
  /// The commanded polyline: tip positions of the waypoints [mm].
  std::vector<std::array<double, 3>> commanded_points_mm;
  double tolerance_mm = 0;  ///< cornering tolerance, drawn in the deviation panel (≤ 0: none)
  std::vector<PlotSample> samples;  ///< in time order (sorted here if not)
  /// How many samples the trajectory has when `samples` is a selection of them
  /// (client/plot_samples.h); 0: samples.size().
  std::size_t sample_count = 0;
  std::vector<PlotEvent> events;
  /// Sentences the HTML page shows above the plot as warnings (the plan's warning notes: the
  /// cell's default or estimated joint limits, the program's guesses).
  std::vector<std::string> warnings;
};

/// The plot as a standalone SVG document (UTF-8, with the XML declaration).
std::string RenderSvg(const PlotData& data);

/// The plot as a self-contained HTML page: the SVG inline and a table of the events.
std::string RenderHtml(const PlotData& data);

/// The line the tip-path panel carries when not every one of `events` has a marker of its
/// own, e.g. "event markers: first 200 of 7,806 events shown (errors first, at most 200
/// markers; 7,606 not marked); --json lists every event"; "" when all `shown`. `beyond_cap`
/// events came after the marker cap, `shared` fell on a marker's pixel, `placeless` have no
/// usable time or point.
std::string MarkerNote(size_t events, size_t shown, size_t beyond_cap, size_t shared,
                       size_t placeless);

/// Writes the plot to `path`: SVG for *.svg, HTML for *.html or *.htm (case-insensitive).
/// @returns InvalidArgumentError naming the path for any other extension;
///          PermissionDeniedError (or NotFoundError) naming the path if it cannot be written.
absl::Status WritePlot(const PlotData& data, const std::string& path);

}  // namespace cellpath::client
