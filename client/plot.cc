#include "client/plot.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <limits>
#include <string>
#include <tuple>
#include <utility>
#include <vector>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "absl/strings/string_view.h"

namespace cellpath::client {
namespace {

// ---------------------------------------------------------------------------------------
// Layout [px]. Every panel's plot area starts at kLeft; legends sit right of kLegendX.

constexpr double kWidth = 1100;
constexpr double kLeft = 80;
constexpr double kTimeWidth = 860;  // plot area of the time panels
constexpr double kLegendX = kLeft + kTimeWidth + 16;
constexpr double kPathTop = 92;
constexpr double kPathWidth = 560, kPathHeight = 420;  // main view of the tip path
constexpr double kInsetLeft = 720, kInsetSize = 300;   // zoom on the worst corner
constexpr double kTimeHeight = 150;                    // plot area of a time panel
constexpr double kTimeGap = 76;  // bottom of one time panel to the top of the next
constexpr double kFirstTimeTop = kPathTop + kPathHeight + 84;
constexpr int kTimePanels = 5;
constexpr double kHeight = kFirstTimeTop + kTimePanels * (kTimeHeight + kTimeGap) - 20;

// Decimation budgets: points per drawn path on the tip path, rows of the HTML table.
constexpr size_t kMaxPathPoints = 12'000;
constexpr size_t kMaxInsetPoints = 4'000;
constexpr size_t kMaxMarkers = 200;
constexpr size_t kMaxTableRows = 1'000;
constexpr size_t kMaxTextChars = 300;

constexpr const char* kJointColors[kPlotJoints] = {"#1f77b4", "#2ca02c", "#9467bd",
                                                   "#8c564b", "#e377c2", "#17becf"};
constexpr const char* kErrorColor = "#d62728";
constexpr const char* kWarningColor = "#ff7f0e";
constexpr const char* kCommandColor = "#222222";
constexpr const char* kPathColor = "#1f77b4";
constexpr const char* kBlendColor = "#2ca02c";
constexpr const char* kBlendBand = "#e3f1e3";
// Labels over curves and bands: a white outline under the glyphs keeps them legible.
constexpr const char* kHalo =
    "stroke=\"white\" stroke-width=\"3\" stroke-linejoin=\"round\" paint-order=\"stroke\"";

// Values beyond this are treated like NaN: they would only flatten every curve to a line.
constexpr double kHuge = 1e15;
constexpr double kNan = std::numeric_limits<double>::quiet_NaN();

bool Usable(double v) { return std::isfinite(v) && std::abs(v) < kHuge; }

// ---------------------------------------------------------------------------------------
// Text.

void AppendReplacement(std::string* out) { out->append("\xEF\xBF\xBD"); }

// Length of the valid UTF-8 sequence at s[i] that is an XML character, or 0.
size_t Utf8Length(absl::string_view s, size_t i) {
  const auto byte = [&](size_t k) { return static_cast<unsigned char>(s[k]); };
  const unsigned char c = byte(i);
  size_t n;
  unsigned char lo = 0x80, hi = 0xBF;  // range of the second byte
  if (c >= 0xC2 && c <= 0xDF) {
    n = 2;
  } else if (c >= 0xE0 && c <= 0xEF) {
    n = 3;
    if (c == 0xE0) lo = 0xA0;
    if (c == 0xED) hi = 0x9F;  // no surrogates
  } else if (c >= 0xF0 && c <= 0xF4) {
    n = 4;
    if (c == 0xF0) lo = 0x90;
    if (c == 0xF4) hi = 0x8F;
  } else {
    return 0;
  }
  if (i + n > s.size()) return 0;
  if (byte(i + 1) < lo || byte(i + 1) > hi) return 0;
  for (size_t k = 2; k < n; ++k) {
    if (byte(i + k) < 0x80 || byte(i + k) > 0xBF) return 0;
  }
  // U+FFFE and U+FFFF are not XML characters.
  if (n == 3 && c == 0xEF && byte(i + 1) == 0xBF && byte(i + 2) >= 0xBE) return 0;
  return n;
}

// 7806 → "7,806".
std::string Thousands(size_t n) {
  std::string digits = std::to_string(n), out;
  for (size_t i = 0; i < digits.size(); ++i) {
    if (i > 0 && (digits.size() - i) % 3 == 0) out += ',';
    out += digits[i];
  }
  return out;
}

}  // namespace

std::string MarkerNote(size_t events, size_t shown, size_t beyond_cap, size_t shared,
                       size_t placeless) {
  if (shown == events) return "";
  std::string note = absl::StrCat("event markers: ", beyond_cap > 0 ? "first " : "",
                                  Thousands(shown), " of ", Thousands(events), " events shown");
  std::vector<std::string> why;
  if (beyond_cap > 0) {
    why.push_back(absl::StrCat("errors first, at most ", Thousands(kMaxMarkers), " markers; ",
                               Thousands(beyond_cap), " not marked"));
  }
  if (shared > 0) why.push_back(absl::StrCat(Thousands(shared), " share a marker's spot"));
  if (placeless > 0)
    why.push_back(absl::StrCat(Thousands(placeless), " without a place on the path"));
  if (!why.empty()) absl::StrAppend(&note, " (", absl::StrJoin(why, "; "), ")");
  return note + "; --json lists every event";
}

namespace {

// XML-escapes text for element content and attribute values: the five special characters
// become entities, control characters a space, invalid UTF-8 U+FFFD; text longer than
// max_chars characters is cut with an ellipsis and the number of characters cut.
std::string Escape(absl::string_view s, size_t max_chars = kMaxTextChars) {
  std::string out;
  out.reserve(s.size() + 8);
  size_t chars = 0;
  for (size_t i = 0; i < s.size();) {
    if (chars++ == max_chars) {
      // Say what was cut: the characters left (UTF-8 lead bytes from here on).
      size_t rest = 0;
      for (size_t k = i; k < s.size(); ++k) {
        rest += (static_cast<unsigned char>(s[k]) & 0xC0) != 0x80 ? 1 : 0;
      }
      absl::StrAppend(&out, "\xE2\x80\xA6 (", rest, " more characters)");
      break;
    }
    const unsigned char c = static_cast<unsigned char>(s[i]);
    if (c < 0x80) {
      switch (c) {
        case '&':
          out.append("&amp;");
          break;
        case '<':
          out.append("&lt;");
          break;
        case '>':
          out.append("&gt;");
          break;
        case '"':
          out.append("&quot;");
          break;
        case '\'':
          out.append("&apos;");
          break;
        default:
          out.push_back(c < 0x20 ? ' ' : static_cast<char>(c));
      }
      ++i;
      continue;
    }
    const size_t n = Utf8Length(s, i);
    if (n == 0) {
      AppendReplacement(&out);
      ++i;
    } else {
      out.append(s.data() + i, n);
      i += n;
    }
  }
  return out;
}

// A pixel coordinate with one decimal, without printf (there are many of them).
void AppendCoordinate(double v, std::string* out) {
  if (!std::isfinite(v)) v = 0;
  v = std::clamp(v, -1e6, 1e6);
  long tenths = std::lround(v * 10);
  if (tenths < 0) {
    out->push_back('-');
    tenths = -tenths;
  }
  char buffer[24];
  int n = 0;
  const long whole = tenths / 10, fraction = tenths % 10;
  long w = whole;
  do {
    buffer[n++] = static_cast<char>('0' + w % 10);
    w /= 10;
  } while (w > 0);
  while (n > 0) out->push_back(buffer[--n]);
  if (fraction != 0) {
    out->push_back('.');
    out->push_back(static_cast<char>('0' + fraction));
  }
}

std::string Px(double v) {
  std::string s;
  AppendCoordinate(v, &s);
  return s;
}

// A value for people: 4 significant digits, "-" when not finite, never "-0".
std::string Number(double v, int digits = 4) {
  if (!std::isfinite(v)) return "-";
  if (v == 0) return "0";
  std::string s = absl::StrFormat("%.*g", digits, v);
  if (s == "-0") s = "0";
  return s;
}

// A tick label: as many decimals as the tick step needs.
std::string TickLabel(double v, double step) {
  if (!std::isfinite(v)) return "-";
  if (std::abs(v) < step * 1e-6) v = 0;
  const double magnitude = std::max(std::abs(v), step);
  if (magnitude >= 1e6 || step < 1e-5) return Number(v, 3);
  const int decimals = std::clamp(static_cast<int>(std::ceil(-std::log10(step) - 1e-9)), 0, 6);
  std::string s = absl::StrFormat("%.*f", decimals, v);
  if (s.find_first_not_of("-0.") == std::string::npos) s = "0";
  return s;
}

// ---------------------------------------------------------------------------------------
// Ranges, axes, ticks.

struct Range {
  double lo = std::numeric_limits<double>::infinity();
  double hi = -std::numeric_limits<double>::infinity();

  void Add(double v) {
    if (!Usable(v)) return;
    lo = std::min(lo, v);
    hi = std::max(hi, v);
  }
  bool empty() const { return !(lo <= hi); }
};

// A range that can be drawn: non-empty, non-zero span, padded by `pad` of the span.
Range Drawable(Range r, double pad) {
  if (r.empty()) return Range{0, 1};
  const double span = r.hi - r.lo;
  if (!(span > 1e-12 * std::max(std::abs(r.lo), std::abs(r.hi))) || span <= 0) {
    const double half = r.lo != 0 ? 0.1 * std::abs(r.lo) : 1.0;
    return Range{r.lo - half, r.hi + half};
  }
  return Range{r.lo - pad * span, r.hi + pad * span};
}

// Maps [lo, hi] to [px0, px1] (px1 < px0 for a y axis pointing up).
struct Axis {
  double lo = 0, hi = 1, px0 = 0, px1 = 1;

  double Map(double v) const { return px0 + (v - lo) * (px1 - px0) / (hi - lo); }
};

// Round tick step (1, 2 or 5 × 10^k) for about `target` ticks over `span`.
double TickStep(double span, int target) {
  const double raw = span / target;
  const double magnitude = std::pow(10.0, std::floor(std::log10(raw)));
  const double r = raw / magnitude;
  const double nice = r < 1.5 ? 1 : r < 3 ? 2 : r < 7 ? 5 : 10;
  return nice * magnitude;
}

std::vector<double> Ticks(double lo, double hi, int target, double* step_out) {
  std::vector<double> ticks;
  const double step = TickStep(hi - lo, target);
  *step_out = step;
  if (!(step > 0) || !std::isfinite(step)) return ticks;
  for (double k = std::ceil(lo / step - 1e-9); ticks.size() < 40; ++k) {
    const double v = k * step;
    if (v > hi + 1e-9 * step) break;
    ticks.push_back(v);
  }
  return ticks;
}

// ---------------------------------------------------------------------------------------
// SVG output.

class Svg {
 public:
  std::string& out() { return out_; }

  void Raw(absl::string_view s) { out_.append(s.data(), s.size()); }

  void Text(double x, double y, absl::string_view text, absl::string_view attributes = "") {
    absl::StrAppend(&out_, "<text x=\"", Px(x), "\" y=\"", Px(y), "\"",
                    attributes.empty() ? "" : " ", attributes, ">", Escape(text), "</text>\n");
  }

  void Line(double x0, double y0, double x1, double y1, absl::string_view attributes = "") {
    absl::StrAppend(&out_, "<line x1=\"", Px(x0), "\" y1=\"", Px(y0), "\" x2=\"", Px(x1),
                    "\" y2=\"", Px(y1), "\"", attributes.empty() ? "" : " ", attributes, "/>\n");
  }

  void Rect(double x, double y, double w, double h, absl::string_view attributes) {
    absl::StrAppend(&out_, "<rect x=\"", Px(x), "\" y=\"", Px(y), "\" width=\"",
                    Px(std::max(w, 0.0)), "\" height=\"", Px(std::max(h, 0.0)), "\" ", attributes,
                    "/>\n");
  }

  // A clip path for a plot area; returns its url().
  std::string Clip(double x, double y, double w, double h) {
    const std::string id = absl::StrCat("clip", clips_++);
    absl::StrAppend(&out_, "<clipPath id=\"", id, "\"><rect x=\"", Px(x), "\" y=\"", Px(y),
                    "\" width=\"", Px(w), "\" height=\"", Px(h), "\"/></clipPath>\n");
    return absl::StrCat("url(#", id, ")");
  }

 private:
  std::string out_;
  int clips_ = 0;
};

// The frame, grid, ticks and tick labels of a plot area.
void DrawAxes(Svg& svg, const Axis& x, const Axis& y, int x_ticks, int y_ticks) {
  const double left = std::min(x.px0, x.px1), right = std::max(x.px0, x.px1);
  const double top = std::min(y.px0, y.px1), bottom = std::max(y.px0, y.px1);
  double x_step, y_step;
  const std::vector<double> xs = Ticks(x.lo, x.hi, x_ticks, &x_step);
  const std::vector<double> ys = Ticks(y.lo, y.hi, y_ticks, &y_step);
  svg.Raw("<g stroke=\"#e4e4e4\" stroke-width=\"1\">\n");
  for (double v : xs) svg.Line(x.Map(v), top, x.Map(v), bottom);
  for (double v : ys) svg.Line(left, y.Map(v), right, y.Map(v));
  svg.Raw("</g>\n<g font-size=\"11\" fill=\"#444\" text-anchor=\"middle\">\n");
  for (double v : xs) svg.Text(x.Map(v), bottom + 14, TickLabel(v, x_step));
  svg.Raw("</g>\n<g font-size=\"11\" fill=\"#444\" text-anchor=\"end\">\n");
  for (double v : ys) svg.Text(left - 5, y.Map(v) + 4, TickLabel(v, y_step));
  svg.Raw("</g>\n");
  svg.Rect(left, top, right - left, bottom - top, "fill=\"none\" stroke=\"#888\"");
}

void DrawAxisLabels(Svg& svg, double left, double top, double width, double height,
                    absl::string_view x_label, absl::string_view y_label) {
  svg.Text(left + width / 2, top + height + 31, x_label,
           "font-size=\"12\" text-anchor=\"middle\" fill=\"#222\"");
  const double x = left - 52, y = top + height / 2;
  svg.Text(
      x, y, y_label,
      absl::StrCat("font-size=\"12\" text-anchor=\"middle\" fill=\"#222\" transform=\"rotate(-90 ",
                   Px(x), " ", Px(y), ")\""));
}

void DrawTitle(Svg& svg, double left, double top, absl::string_view title) {
  svg.Text(left, top - 9, title, "font-size=\"13\" font-weight=\"bold\" fill=\"#111\"");
}

// A legend entry: a short line (or a box) in a colour, and a name.
void LegendEntry(Svg& svg, double x, double y, absl::string_view color, absl::string_view name,
                 absl::string_view line_attributes = "stroke-width=\"2\"") {
  if (absl::StartsWith(line_attributes, "box")) {  // "box" or "box <opacity>"
    const absl::string_view opacity =
        line_attributes.size() > 4 ? line_attributes.substr(4) : absl::string_view("1");
    svg.Rect(x, y - 8, 18, 10,
             absl::StrCat("fill=\"", color, "\" fill-opacity=\"", opacity,
                          "\" stroke=\"#bbb\" stroke-width=\"0.5\""));
  } else {
    svg.Line(x, y - 3, x + 18, y - 3, absl::StrCat("stroke=\"", color, "\" ", line_attributes));
  }
  svg.Text(x + 24, y + 1, name, "font-size=\"11\" fill=\"#222\"");
}

// ---------------------------------------------------------------------------------------
// Decimation.

// Builds an SVG path "M x,y L x,y x,y …" through points given in pixels.
class PathData {
 public:
  PathData(double step_px, size_t max_points) : step_(step_px), max_points_(max_points) {}

  // Adds a point; it is kept when it is at least one step from the last one kept (a new
  // subpath starting there continues from the first point that is not).
  void Point(double x, double y) {
    if (points_ >= max_points_) return;
    const double dx = x - last_x_, dy = y - last_y_;
    if (points_ > 0 && dx * dx + dy * dy < step_ * step_) return;
    if (!pen_down_) {
      CloseDot();
      d_.append(d_.empty() ? "M" : " M");
    } else {
      d_.append(subpath_points_ == 1 ? " L" : " ");
    }
    AppendCoordinate(x, &d_);
    d_.push_back(',');
    AppendCoordinate(y, &d_);
    ++subpath_points_;
    ++points_;
    last_x_ = x;
    last_y_ = y;
    pen_down_ = true;
  }

  // The next point starts a new subpath.
  void Break() { pen_down_ = false; }

  std::string Finish() {
    CloseDot();
    return std::move(d_);
  }

 private:
  // A subpath of one point draws nothing: make it a dot (round caps).
  void CloseDot() {
    if (subpath_points_ == 1) d_.append(" l0,0");
    subpath_points_ = 0;
  }

  double step_;
  size_t max_points_;
  std::string d_;
  size_t points_ = 0, subpath_points_ = 0;
  double last_x_ = 0, last_y_ = 0;
  bool pen_down_ = false;
};

// What a path visitor says about point i.
enum class Visit { kSkip, kBreak, kDraw };

// Decimates a polyline of n points for drawing: `visit(i, &x, &y)` gives point i in pixels
// and whether it is drawn (kDraw), interrupts the line (kBreak) or is ignored (kSkip, e.g.
// NaN). The step between kept points is the larger of half a pixel and the drawn length over
// max_points, so at most about max_points points are kept however long the input.
template <class Visitor>
std::string DecimatedPath(size_t n, Visitor visit, size_t max_points) {
  double length = 0, px = 0, py = 0;
  bool have = false, previous_drawn = false;
  for (size_t i = 0; i < n; ++i) {
    double x, y;
    const Visit v = visit(i, &x, &y);
    if (v == Visit::kSkip) continue;
    const bool drawn = v == Visit::kDraw;
    if (have && (drawn || previous_drawn)) {
      length += std::sqrt((x - px) * (x - px) + (y - py) * (y - py));
    }
    px = x;
    py = y;
    have = true;
    previous_drawn = drawn;
  }
  PathData path(std::max(0.5, length / static_cast<double>(max_points)), 2 * max_points);
  for (size_t i = 0; i < n; ++i) {
    double x, y;
    const Visit v = visit(i, &x, &y);
    if (v == Visit::kSkip) continue;
    if (v == Visit::kBreak) {
      path.Break();
    } else {
      path.Point(x, y);
    }
  }
  return path.Finish();
}

// A point of a decimated time curve, in data units.
struct CurvePoint {
  double t, v;
  bool break_before;  // starts a new piece of the line
};

// Decimates one time curve to pixel columns as the samples stream by, in time order: per
// column the minimum and the maximum in their time order, so peaks survive. Non-finite
// values are ignored; crossing a column boundary after one breaks the line.
class ColumnDecimator {
 public:
  void Add(int column, double t, double v) {
    if (!Usable(v)) {
      nan_seen_ = true;
      return;
    }
    if (column != column_) {
      Flush();
      if (nan_seen_) break_next_ = true;
      column_ = column;
      min_v_ = max_v_ = v;
      min_t_ = max_t_ = t;
      have_ = true;
    } else {
      if (v < min_v_) min_v_ = v, min_t_ = t;
      if (v > max_v_) max_v_ = v, max_t_ = t;
    }
    nan_seen_ = false;
  }

  std::vector<CurvePoint> Finish() {
    Flush();
    return std::move(points_);
  }

 private:
  void Emit(double t, double v) {
    points_.push_back({t, v, break_next_});
    break_next_ = false;
  }

  void Flush() {
    if (!have_) return;
    if (min_t_ <= max_t_) {
      Emit(min_t_, min_v_);
      if (max_t_ != min_t_) Emit(max_t_, max_v_);
    } else {
      Emit(max_t_, max_v_);
      Emit(min_t_, min_v_);
    }
    have_ = false;
  }

  std::vector<CurvePoint> points_;
  int column_ = std::numeric_limits<int>::min();
  double min_v_ = 0, min_t_ = 0, max_v_ = 0, max_t_ = 0;
  bool nan_seen_ = false, break_next_ = true, have_ = false;
};

// The SVG path data of a decimated curve with its values times `scale`.
std::string CurvePath(const std::vector<CurvePoint>& points, double scale, const Axis& x,
                      const Axis& y) {
  std::string d;
  d.reserve(points.size() * 12);
  size_t subpath_points = 0;
  for (const CurvePoint& p : points) {
    if (p.break_before || d.empty()) {
      if (subpath_points == 1) d.append(" l0,0");
      d.append(d.empty() ? "M" : " M");
      subpath_points = 0;
    } else {
      d.append(subpath_points == 1 ? " L" : " ");
    }
    AppendCoordinate(x.Map(p.t), &d);
    d.push_back(',');
    AppendCoordinate(y.Map(scale * p.v), &d);
    ++subpath_points;
  }
  if (subpath_points == 1) d.append(" l0,0");
  return d;
}

// Spans of time in pixels, merged per pixel column, with labels.
struct Band {
  double x0 = 0, x1 = 0;  // [px]
  std::string label;
};

// Merges time spans into bands over the pixel columns of axis x (a span narrower than a
// column still covers one). `spans` are (start, end, label) in seconds.
std::vector<Band> Bands(const std::vector<std::tuple<double, double, absl::string_view>>& spans,
                        const Axis& x) {
  const int columns = static_cast<int>(std::abs(x.px1 - x.px0));
  std::vector<int> coverage(columns + 1, 0);
  std::vector<std::pair<int, absl::string_view>> starts;  // column, label
  const double scale = columns / (x.hi - x.lo);
  const auto column_of = [&](double t) {
    return static_cast<int>(std::clamp(std::floor((t - x.lo) * scale), 0.0, columns - 1.0));
  };
  for (const auto& [start, end, label] : spans) {
    double a = start, b = end;
    if (!Usable(a)) a = b;
    if (!Usable(b)) b = a;
    if (!Usable(a)) continue;
    if (b < a) std::swap(a, b);
    if (b < x.lo || a > x.hi) continue;
    const int c0 = column_of(a), c1 = column_of(b);
    ++coverage[c0];
    --coverage[c1 + 1];
    starts.emplace_back(c0, label);
  }
  std::sort(starts.begin(), starts.end(),
            [](const auto& a, const auto& b) { return a.first < b.first; });
  std::vector<Band> bands;
  std::vector<int> band_start_columns;
  int depth = 0, open = -1;
  for (int c = 0; c <= columns; ++c) {
    depth += coverage[c];
    if (depth > 0 && open < 0) open = c;
    if ((depth <= 0 || c == columns) && open >= 0) {
      const int end = depth > 0 ? c + 1 : c;
      bands.push_back(Band{x.px0 + open, x.px0 + end, ""});
      band_start_columns.push_back(open);
      open = -1;
    }
  }
  // Label each band with the kinds that start in it (up to two, then "+n").
  std::vector<std::vector<absl::string_view>> kinds(bands.size());
  std::vector<int> more(bands.size(), 0);
  for (const auto& [c, label] : starts) {
    auto it = std::upper_bound(band_start_columns.begin(), band_start_columns.end(), c);
    if (it == band_start_columns.begin()) continue;
    const size_t b = static_cast<size_t>(it - band_start_columns.begin()) - 1;
    auto& k = kinds[b];
    if (std::find(k.begin(), k.end(), label) != k.end()) continue;
    if (k.size() < 2) {
      k.push_back(label);
    } else {
      ++more[b];
    }
  }
  for (size_t b = 0; b < bands.size(); ++b) {
    for (absl::string_view k : kinds[b]) {
      absl::StrAppend(&bands[b].label, bands[b].label.empty() ? "" : ", ", k);
    }
    if (more[b] > 0) absl::StrAppend(&bands[b].label, " +", more[b]);
  }
  return bands;
}

// ---------------------------------------------------------------------------------------
// The tip path projection.

using Vec3 = std::array<double, 3>;

double Dot(const Vec3& a, const Vec3& b) { return a[0] * b[0] + a[1] * b[1] + a[2] * b[2]; }

Vec3 Cross(const Vec3& a, const Vec3& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

// Eigen decomposition of a symmetric 3×3 matrix by Jacobi rotations: eigenvalues descending,
// eigenvectors as the columns of `vectors` (vectors[row][column]).
void SymmetricEigen(double m[3][3], double values[3], double vectors[3][3]) {
  double v[3][3] = {{1, 0, 0}, {0, 1, 0}, {0, 0, 1}};
  for (int sweep = 0; sweep < 50; ++sweep) {
    const double off = m[0][1] * m[0][1] + m[0][2] * m[0][2] + m[1][2] * m[1][2];
    const double diagonal = m[0][0] * m[0][0] + m[1][1] * m[1][1] + m[2][2] * m[2][2];
    if (off <= 1e-30 * diagonal || off == 0) break;
    for (int p = 0; p < 2; ++p) {
      for (int q = p + 1; q < 3; ++q) {
        if (m[p][q] == 0) continue;
        const double theta = (m[q][q] - m[p][p]) / (2 * m[p][q]);
        const double t = (theta >= 0 ? 1 : -1) / (std::abs(theta) + std::sqrt(theta * theta + 1));
        const double c = 1 / std::sqrt(t * t + 1), s = t * c;
        for (int k = 0; k < 3; ++k) {  // m = Jᵀ m J
          const double mkp = m[k][p], mkq = m[k][q];
          m[k][p] = c * mkp - s * mkq;
          m[k][q] = s * mkp + c * mkq;
        }
        for (int k = 0; k < 3; ++k) {
          const double mpk = m[p][k], mqk = m[q][k];
          m[p][k] = c * mpk - s * mqk;
          m[q][k] = s * mpk + c * mqk;
        }
        for (int k = 0; k < 3; ++k) {
          const double vkp = v[k][p], vkq = v[k][q];
          v[k][p] = c * vkp - s * vkq;
          v[k][q] = s * vkp + c * vkq;
        }
      }
    }
  }
  int order[3] = {0, 1, 2};
  std::sort(order, order + 3, [&](int a, int b) { return m[a][a] > m[b][b]; });
  for (int i = 0; i < 3; ++i) {
    values[i] = m[order[i]][order[i]];
    for (int k = 0; k < 3; ++k) vectors[k][i] = v[k][order[i]];
  }
}

// The plane the tip path is drawn in: u and v directions and their axis labels.
struct Projection {
  Vec3 u{1, 0, 0}, v{0, 1, 0};
  std::string u_label = "x [mm]", v_label = "y [mm]";
  std::string name = "x\xE2\x80\x93y plane";
};

std::string DirectionLabel(const char* name, const Vec3& e) {
  std::string s = absl::StrCat(name, " = ");
  const char* axes[3] = {"x", "y", "z"};
  bool first = true;
  for (int k = 0; k < 3; ++k) {
    if (std::abs(e[k]) < 0.0005) continue;
    const std::string magnitude = absl::StrFormat("%.3f", std::abs(e[k]));
    if (first) {
      absl::StrAppend(&s, e[k] < 0 ? "\xE2\x88\x92" : "", magnitude, "\xC2\xB7", axes[k]);
    } else {
      absl::StrAppend(&s, e[k] < 0 ? " \xE2\x88\x92 " : " + ", magnitude, "\xC2\xB7", axes[k]);
    }
    first = false;
  }
  return absl::StrCat(s, " [mm]");
}

// The coordinate plane normal to axis k, viewed with the other two axes right and up.
Projection CoordinatePlane(int k) {
  Projection p;
  if (k == 2) return p;
  if (k == 1) {
    p.v = {0, 0, 1};
    p.v_label = "z [mm]";
    p.name = "x\xE2\x80\x93z plane";
  } else {
    p.u = {0, 1, 0};
    p.v = {0, 0, 1};
    p.u_label = "y [mm]";
    p.v_label = "z [mm]";
    p.name = "y\xE2\x80\x93z plane";
  }
  return p;
}

// Accumulates the mean and covariance of points, shifted by the first one for accuracy.
class PointMoments {
 public:
  void Add(const Vec3& p) {
    if (n_ == 0) origin_ = p;
    const double d[3] = {p[0] - origin_[0], p[1] - origin_[1], p[2] - origin_[2]};
    for (int a = 0; a < 3; ++a) {
      sum_[a] += d[a];
      for (int b = 0; b < 3; ++b) products_[a][b] += d[a] * d[b];
    }
    ++n_;
  }

  size_t count() const { return n_; }

  // The covariance [mm²] (zero without points).
  void Covariance(double covariance[3][3]) const {
    const double n = static_cast<double>(std::max<size_t>(n_, 1));
    for (int a = 0; a < 3; ++a) {
      for (int b = 0; b < 3; ++b) {
        covariance[a][b] = products_[a][b] / n - (sum_[a] / n) * (sum_[b] / n);
      }
    }
  }

 private:
  size_t n_ = 0;
  Vec3 origin_{};
  double sum_[3] = {0, 0, 0};
  double products_[3][3] = {};
};

// The plane that shows the points best: a coordinate plane when the points' principal plane
// is within 20° of it, else the principal plane itself (the two largest principal directions).
Projection ChooseProjection(const PointMoments& moments) {
  if (moments.count() < 2) return Projection{};
  double covariance[3][3];
  moments.Covariance(covariance);
  double values[3], vectors[3][3];
  SymmetricEigen(covariance, values, vectors);
  if (!(values[0] > 1e-12)) return Projection{};  // all points within 1e-6 mm
  const Vec3 e1 = {vectors[0][0], vectors[1][0], vectors[2][0]};
  Vec3 normal = {vectors[0][2], vectors[1][2], vectors[2][2]};
  if (!(values[1] > 1e-9 * values[0])) {
    // Collinear: the coordinate plane that contains the line best.
    int k = 0;
    for (int i = 1; i < 3; ++i) {
      if (std::abs(e1[i]) <= std::abs(e1[k])) k = i;
    }
    return CoordinatePlane(k);
  }
  int largest = 0;
  for (int i = 1; i < 3; ++i) {
    if (std::abs(normal[i]) > std::abs(normal[largest])) largest = i;
  }
  if (std::abs(normal[largest]) >= std::cos(20.0 * 3.14159265358979 / 180)) {
    return CoordinatePlane(largest);
  }
  Projection p;
  int u_largest = 0;
  for (int i = 1; i < 3; ++i) {
    if (std::abs(e1[i]) > std::abs(e1[u_largest])) u_largest = i;
  }
  p.u = e1;
  if (p.u[u_largest] < 0) p.u = {-e1[0], -e1[1], -e1[2]};
  if (normal[largest] < 0) normal = {-normal[0], -normal[1], -normal[2]};
  p.v = Cross(normal, p.u);
  p.u_label = DirectionLabel("u", p.u);
  p.v_label = DirectionLabel("v", p.v);
  p.name = "principal plane";
  return p;
}

// ---------------------------------------------------------------------------------------
// The plot.

bool IsError(const PlotEvent& e) { return absl::AsciiStrToLower(e.severity) == "error"; }

// Indices of the decimated time curves.
constexpr int kFeedCurve = 0;
constexpr int kProgrammedFeedCurve = 1;
constexpr int kPositionCurves = 2;
constexpr int kVelocityCurves = kPositionCurves + kPlotJoints;
constexpr int kAccelerationCurves = kVelocityCurves + kPlotJoints;
constexpr int kDeviationCurve = kAccelerationCurves + kPlotJoints;
constexpr int kCurveCount = kDeviationCurve + 1;

Vec3 SamplePoint(const PlotSample& s) { return {s.x_mm, s.y_mm, s.z_mm}; }

bool Usable3(const Vec3& p) { return Usable(p[0]) && Usable(p[1]) && Usable(p[2]); }

class Plotter {
 public:
  // Reads the samples twice, in memory order and then in time order, and keeps only what is
  // drawn: decimated curves, projected tip positions and blend flags.
  explicit Plotter(const PlotData& data) : data_(data) {
    PointMoments moments;
    for (const Vec3& p : data.commanded_points_mm) {
      if (Usable3(p)) moments.Add(p);
    }
    ordered_.reserve(data.samples.size());
    for (const PlotSample& s : data.samples) {
      if (!Usable(s.t_s)) continue;
      ordered_.push_back(&s);
      const Vec3 p = SamplePoint(s);
      if (Usable3(p)) moments.Add(p);
    }
    const auto earlier = [](const PlotSample* a, const PlotSample* b) { return a->t_s < b->t_s; };
    if (!std::is_sorted(ordered_.begin(), ordered_.end(), earlier)) {
      std::stable_sort(ordered_.begin(), ordered_.end(), earlier);
    }
    projection_ = ChooseProjection(moments);
    for (int j = 0; j < kPlotJoints; ++j) {
      const bool named =
          j < static_cast<int>(data.joint_names.size()) && !data.joint_names[j].empty();
      joint_names_[j] = named ? data.joint_names[j] : absl::StrCat("J", j + 1);
    }
    Range t;
    if (!ordered_.empty()) {
      t.Add(ordered_.front()->t_s);
      t.Add(ordered_.back()->t_s);
    } else {
      for (const PlotEvent& e : data.events) {
        t.Add(e.start_s);
        t.Add(e.end_s);
      }
    }
    if (t.empty()) t = Range{0, 1};
    if (!(t.hi > t.lo)) t.hi = t.lo + 1;
    time_ = Axis{t.lo, t.hi, kLeft, kLeft + kTimeWidth};

    std::array<ColumnDecimator, kCurveCount> decimators;
    std::vector<std::tuple<double, double, absl::string_view>> blends;
    const double per_second = kTimeWidth / (t.hi - t.lo);
    uv_.reserve(ordered_.size());
    in_blend_.reserve(ordered_.size());
    double worst_blend = 0, worst_any = 0;
    long worst_any_index = -1;
    for (size_t i = 0; i < ordered_.size(); ++i) {
      const PlotSample& s = *ordered_[i];
      const int c = static_cast<int>(
          std::clamp(std::floor((s.t_s - t.lo) * per_second), 0.0, kTimeWidth - 1));
      decimators[kFeedCurve].Add(c, s.t_s, s.feed_mm_per_s);
      if (s.programmed_feed_mm_per_s > 0) {
        decimators[kProgrammedFeedCurve].Add(c, s.t_s, s.programmed_feed_mm_per_s);
      }
      decimators[kDeviationCurve].Add(c, s.t_s, s.deviation_mm);
      for (int j = 0; j < kPlotJoints; ++j) {
        decimators[kPositionCurves + j].Add(c, s.t_s, s.joint_positions_deg[j]);
        decimators[kVelocityCurves + j].Add(c, s.t_s, s.joint_velocities_deg_per_s[j]);
        decimators[kAccelerationCurves + j].Add(c, s.t_s, s.joint_accelerations_deg_per_s2[j]);
      }
      const Vec3 p = SamplePoint(s);
      const bool usable = Usable3(p);
      uv_.push_back(usable ? std::array<double, 2>{Dot(projection_.u, p), Dot(projection_.v, p)}
                           : std::array<double, 2>{kNan, kNan});
      in_blend_.push_back(s.in_blend);
      if (s.in_blend && (i == 0 || !ordered_[i - 1]->in_blend)) {
        blends.emplace_back(s.t_s, s.t_s, "");
      }
      if (s.in_blend) std::get<1>(blends.back()) = s.t_s;
      if (usable && Usable(s.deviation_mm)) {
        if (s.in_blend && s.deviation_mm > worst_blend) {
          worst_blend = s.deviation_mm;
          worst_ = static_cast<long>(i);
        }
        if (s.deviation_mm > worst_any) {
          worst_any = s.deviation_mm;
          worst_any_index = static_cast<long>(i);
        }
      }
    }
    if (worst_ < 0) worst_ = worst_any_index;
    for (int k = 0; k < kCurveCount; ++k) curves_[k] = decimators[k].Finish();

    std::vector<std::tuple<double, double, absl::string_view>> errors, warnings;
    for (const PlotEvent& e : data.events) {
      (IsError(e) ? errors : warnings).emplace_back(e.start_s, e.end_s, e.kind);
    }
    error_bands_ = Bands(errors, time_);
    warning_bands_ = Bands(warnings, time_);
    blend_bands_ = Bands(blends, time_);
  }

  std::string Render() {
    absl::StrAppend(&svg_.out(), "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"", Px(kWidth),
                    "\" height=\"", Px(kHeight), "\" viewBox=\"0 0 ", Px(kWidth), " ", Px(kHeight),
                    "\" font-family=\"DejaVu Sans, Helvetica, Arial, sans-serif\">\n");
    svg_.Raw(absl::StrCat("<title>", Escape(data_.title), "</title>\n"));
    svg_.Rect(0, 0, kWidth, kHeight, "fill=\"white\"");
    svg_.Text(kLeft, 30, data_.title.empty() ? "cellpath trajectory" : data_.title,
              "font-size=\"18\" font-weight=\"bold\" fill=\"#111\"");
    svg_.Text(kLeft, 52, Subtitle(), "font-size=\"12\" fill=\"#555\"");
    DrawTipPath();
    double top = kFirstTimeTop;
    DrawFeed(top);
    top += kTimeHeight + kTimeGap;
    DrawJointPositions(top);
    top += kTimeHeight + kTimeGap;
    DrawJointLimited(top, /*velocity=*/true);
    top += kTimeHeight + kTimeGap;
    DrawJointLimited(top, /*velocity=*/false);
    top += kTimeHeight + kTimeGap;
    DrawDeviation(top);
    svg_.Raw("</svg>\n");
    return std::move(svg_.out());
  }

 private:
  std::string Subtitle() const {
    int errors = 0, warnings = 0;
    for (const PlotEvent& e : data_.events) (IsError(e) ? errors : warnings)++;
    std::string s = absl::StrCat(ordered_.size(), " samples");
    if (data_.sample_count > data_.samples.size()) {
      s = absl::StrCat(data_.sample_count, " samples (", ordered_.size(), " kept for drawing)");
    }
    if (!ordered_.empty()) {
      absl::StrAppend(&s, " over ", Number(ordered_.back()->t_s - ordered_.front()->t_s), " s");
    }
    absl::StrAppend(&s, ", ", data_.commanded_points_mm.size(), " commanded points");
    if (data_.tolerance_mm > 0)
      absl::StrAppend(&s, ", tolerance ", Number(data_.tolerance_mm), " mm");
    absl::StrAppend(&s, ", ", errors, errors == 1 ? " error" : " errors", ", ", warnings,
                    warnings == 1 ? " warning" : " warnings");
    return s;
  }

  // --- time panels ---------------------------------------------------------------------

  struct Curve {
    std::string name;
    const char* color;
    int index;  // into curves_
    double scale = 1;
  };

  struct Level {  // a horizontal line
    double value;
    std::string color;
    std::string label;  // drawn at the right end, inside the plot
  };

  // One time panel: bands (blends, then events), the curves, level lines, legend.
  void DrawTimePanel(double top, absl::string_view title, absl::string_view y_label,
                     const std::vector<Curve>& curves, Range y_range,
                     const std::vector<Level>& levels, bool blend_bands) {
    DrawTitle(svg_, kLeft, top, title);
    for (const Curve& c : curves) {
      for (const CurvePoint& p : curves_[c.index]) y_range.Add(c.scale * p.v);
    }
    for (const Level& l : levels) y_range.Add(l.value);
    const Range r = Drawable(y_range, 0.06);
    const Axis y{r.lo, r.hi, top + kTimeHeight, top};
    if (blend_bands) {
      svg_.Raw(absl::StrCat("<g fill=\"", kBlendBand, "\">\n"));
      for (const Band& b : blend_bands_) svg_.Rect(b.x0, top, b.x1 - b.x0, kTimeHeight, "");
      svg_.Raw("</g>\n");
    }
    DrawAxes(svg_, time_, y, 12, 5);
    DrawAxisLabels(svg_, kLeft, top, kTimeWidth, kTimeHeight, "time [s]", y_label);
    DrawEventBands(top);
    const std::string clip = svg_.Clip(kLeft, top, kTimeWidth, kTimeHeight);
    svg_.Raw(absl::StrCat("<g clip-path=\"", clip, "\" fill=\"none\">\n"));
    for (const Level& l : levels) {
      if (!Usable(l.value)) continue;
      svg_.Line(
          kLeft, y.Map(l.value), kLeft + kTimeWidth, y.Map(l.value),
          absl::StrCat("stroke=\"", l.color, "\" stroke-width=\"1.2\" stroke-dasharray=\"6 4\""));
    }
    for (const Curve& c : curves) {
      const std::string d = CurvePath(curves_[c.index], c.scale, time_, y);
      if (d.empty()) continue;
      absl::StrAppend(
          &svg_.out(), "<path d=\"", d, "\" stroke=\"", c.color,
          "\" stroke-width=\"1.4\" stroke-linejoin=\"round\" stroke-linecap=\"round\"/>\n");
    }
    svg_.Raw("</g>\n");
    svg_.Raw(absl::StrCat("<g font-size=\"10\" text-anchor=\"end\" ", kHalo, ">\n"));
    for (const Level& l : levels) {
      if (!Usable(l.value) || l.label.empty()) continue;
      svg_.Text(kLeft + kTimeWidth - 4, y.Map(l.value) - 3, l.label,
                absl::StrCat("fill=\"", l.color, "\""));
    }
    svg_.Raw("</g>\n");
    if (ordered_.empty()) {
      svg_.Text(kLeft + kTimeWidth / 2, top + kTimeHeight / 2, "no samples",
                "font-size=\"14\" fill=\"#999\" text-anchor=\"middle\"");
    }
    double legend_y = top + 10;
    if (curves.size() > 1) {
      for (const Curve& c : curves) {
        LegendEntry(svg_, kLegendX, legend_y, c.color, c.name);
        legend_y += 16;
      }
    }
    legend_y_ = legend_y;
  }

  void DrawEventBands(double top) {
    const auto draw = [&](const std::vector<Band>& bands, const char* color, double label_y) {
      if (bands.empty()) return;
      svg_.Raw(absl::StrCat("<g fill=\"", color, "\" fill-opacity=\"0.25\">\n"));
      for (const Band& b : bands) {
        svg_.Rect(b.x0, top, std::max(b.x1 - b.x0, 2.0), kTimeHeight, "");
      }
      svg_.Raw(absl::StrCat("</g>\n<g font-size=\"10\" fill=\"", color, "\" ", kHalo, ">\n"));
      double free_x = -1e9;
      for (const Band& b : bands) {
        if (b.label.empty() || b.x0 < free_x || b.x0 > kLeft + kTimeWidth - 30) continue;
        svg_.Text(b.x0 + 2, top + label_y, b.label);
        free_x = b.x0 + 6.2 * static_cast<double>(b.label.size()) + 10;
      }
      svg_.Raw("</g>\n");
    };
    draw(error_bands_, kErrorColor, 11);
    draw(warning_bands_, kWarningColor, 23);
  }

  void DrawFeed(double top) {
    Range r;
    r.Add(0);
    DrawTimePanel(top, "Feed (tip speed): programmed and achieved", "feed [mm/s]",
                  {Curve{"programmed feed", kCommandColor, kProgrammedFeedCurve},
                   Curve{"feed", kPathColor, kFeedCurve}},
                  r, {}, true);
    double y = top + 10;
    LegendEntry(svg_, kLegendX, y, kPathColor, "achieved feed");
    LegendEntry(svg_, kLegendX, y + 16, kCommandColor, "programmed feed");
    LegendEntry(svg_, kLegendX, y + 32, kBlendBand, "corner blend", "box");
    LegendEntry(svg_, kLegendX, y + 48, kErrorColor, "error event", "box 0.25");
    LegendEntry(svg_, kLegendX, y + 64, kWarningColor, "warning event", "box 0.25");
  }

  void DrawJointPositions(double top) {
    std::vector<Curve> curves;
    for (int j = 0; j < kPlotJoints; ++j) {
      curves.push_back(Curve{joint_names_[j], kJointColors[j], kPositionCurves + j});
    }
    DrawTimePanel(top, "Joint positions", "position [deg]", curves, Range{}, {}, false);
  }

  // Velocities or accelerations: percent of the limits when all six are known, else
  // absolute values with the known limits as dashed lines.
  void DrawJointLimited(double top, bool velocity) {
    const std::array<double, kPlotJoints>& limits =
        velocity ? data_.velocity_limits_deg_per_s : data_.acceleration_limits_deg_per_s2;
    bool all_known = true;
    for (double l : limits) all_known = all_known && Usable(l) && l > 0;
    const std::string unit = velocity ? "deg/s" : "deg/s\xC2\xB2";
    const std::string quantity = velocity ? "velocity" : "acceleration";
    const std::string quantities = velocity ? "velocities" : "accelerations";
    std::vector<Curve> curves;
    std::vector<Level> levels;
    for (int j = 0; j < kPlotJoints; ++j) {
      const double scale = all_known ? 100 / limits[j] : 1;
      curves.push_back(Curve{joint_names_[j], kJointColors[j],
                             (velocity ? kVelocityCurves : kAccelerationCurves) + j, scale});
    }
    std::string title, y_label;
    if (all_known) {
      title = absl::StrCat("Joint ", quantities, " as percent of each joint's limit");
      y_label = absl::StrCat(quantity, " / limit [%]");
      levels.push_back({100, kErrorColor, "limit +100 %"});
      levels.push_back({-100, kErrorColor,
                        "limit \xE2\x88\x92"
                        "100 %"});
    } else {
      title = absl::StrCat("Joint ", quantities, " (absolute; dashed: the known limits)");
      y_label = absl::StrCat(quantity, " [", unit, "]");
      for (int j = 0; j < kPlotJoints; ++j) {
        if (!Usable(limits[j]) || !(limits[j] > 0)) continue;
        levels.push_back({limits[j], kJointColors[j], ""});
        levels.push_back({-limits[j], kJointColors[j], ""});
      }
    }
    DrawTimePanel(top, title, y_label, curves, Range{}, levels, false);
    if (all_known) {
      LegendEntry(svg_, kLegendX, legend_y_, kErrorColor, "\xC2\xB1limit",
                  "stroke-width=\"1.2\" stroke-dasharray=\"6 4\"");
    } else if (!levels.empty()) {
      LegendEntry(svg_, kLegendX, legend_y_, "#666", "\xC2\xB1limit (joint colour)",
                  "stroke-width=\"1.2\" stroke-dasharray=\"6 4\"");
    }
  }

  void DrawDeviation(double top) {
    Range r;
    r.Add(0);
    std::vector<Level> levels;
    if (Usable(data_.tolerance_mm) && data_.tolerance_mm > 0) {
      levels.push_back({data_.tolerance_mm, kErrorColor,
                        absl::StrCat("tolerance ", Number(data_.tolerance_mm), " mm")});
    }
    DrawTimePanel(top, "Deviation of the tip from the commanded path", "deviation [mm]",
                  {Curve{"deviation", kPathColor, kDeviationCurve}}, r, levels, true);
    LegendEntry(svg_, kLegendX, top + 10, kPathColor, "deviation");
    LegendEntry(svg_, kLegendX, top + 26, kBlendBand, "corner blend", "box");
    if (!levels.empty()) {
      LegendEntry(svg_, kLegendX, top + 42, kErrorColor, "tolerance",
                  "stroke-width=\"1.2\" stroke-dasharray=\"6 4\"");
    }
  }

  // --- tip path ------------------------------------------------------------------------

  void DrawTipPath() {
    DrawTitle(svg_, kLeft, kPathTop, "Tip path: commanded polyline, sampled tip, corner blends");
    Range u, v;
    for (const Vec3& p : data_.commanded_points_mm) {
      if (!Usable3(p)) continue;
      u.Add(Dot(projection_.u, p));
      v.Add(Dot(projection_.v, p));
    }
    for (const std::array<double, 2>& p : uv_) {
      u.Add(p[0]);
      v.Add(p[1]);
    }
    u = Drawable(u, 0.05);
    v = Drawable(v, 0.05);
    // Equal scale on both axes, centred.
    const double scale = std::min(kPathWidth / (u.hi - u.lo), kPathHeight / (v.hi - v.lo));
    const double u_mid = (u.lo + u.hi) / 2, v_mid = (v.lo + v.hi) / 2;
    const double u_half = kPathWidth / scale / 2, v_half = kPathHeight / scale / 2;
    const Axis x{u_mid - u_half, u_mid + u_half, kLeft, kLeft + kPathWidth};
    const Axis y{v_mid - v_half, v_mid + v_half, kPathTop + kPathHeight, kPathTop};
    DrawAxes(svg_, x, y, 8, 6);
    DrawAxisLabels(svg_, kLeft, kPathTop, kPathWidth, kPathHeight, projection_.u_label,
                   projection_.v_label);
    svg_.Text(kLeft + kPathWidth, kPathTop - 9, absl::StrCat("view: ", projection_.name),
              "font-size=\"11\" fill=\"#555\" text-anchor=\"end\"");
    const std::string clip = svg_.Clip(kLeft, kPathTop, kPathWidth, kPathHeight);
    DrawPaths(x, y, clip, kMaxPathPoints, /*window=*/nullptr);
    if (data_.commanded_points_mm.size() <= 200) {
      svg_.Raw(absl::StrCat("<g clip-path=\"", clip, "\" fill=\"", kCommandColor, "\">\n"));
      for (const Vec3& p : data_.commanded_points_mm) {
        if (!Usable3(p)) continue;
        absl::StrAppend(&svg_.out(), "<circle cx=\"", Px(x.Map(Dot(projection_.u, p))), "\" cy=\"",
                        Px(y.Map(Dot(projection_.v, p))), "\" r=\"2.2\"/>\n");
      }
      svg_.Raw("</g>\n");
    }
    DrawMarkers(x, y, clip, data_.events.size() <= 12);
    if (ordered_.empty() && data_.commanded_points_mm.empty()) {
      svg_.Text(kLeft + kPathWidth / 2, kPathTop + kPathHeight / 2, "no tip path",
                "font-size=\"14\" fill=\"#999\" text-anchor=\"middle\"");
    }
    DrawInset(x, y);
    // Legend under the inset.
    double ly = kPathTop + kInsetSize + 70;
    LegendEntry(svg_, kInsetLeft, ly, kCommandColor, "commanded polyline", "stroke-width=\"1\"");
    LegendEntry(svg_, kInsetLeft, ly + 16, kPathColor, "sampled tip path", "stroke-width=\"1.4\"");
    LegendEntry(svg_, kInsetLeft, ly + 32, kBlendColor, "corner blend",
                "stroke-width=\"5\" stroke-opacity=\"0.45\"");
    svg_.Raw(absl::StrCat("<circle cx=\"", Px(kInsetLeft + 9), "\" cy=\"", Px(ly + 45),
                          "\" r=\"4.5\" fill=\"none\" stroke=\"", kErrorColor,
                          "\" stroke-width=\"2\"/>\n"));
    svg_.Text(kInsetLeft + 24, ly + 49, "error event (at its start)",
              "font-size=\"11\" fill=\"#222\"");
    svg_.Raw(absl::StrCat("<circle cx=\"", Px(kInsetLeft + 9), "\" cy=\"", Px(ly + 61),
                          "\" r=\"4.5\" fill=\"none\" stroke=\"", kWarningColor,
                          "\" stroke-width=\"2\"/>\n"));
    svg_.Text(kInsetLeft + 24, ly + 65, "warning event (at its start)",
              "font-size=\"11\" fill=\"#222\"");
  }

  // The commanded polyline, the blends and the sampled path in a view (x, y); with a window
  // (the inset) only the points near it are considered.
  void DrawPaths(const Axis& x, const Axis& y, const std::string& clip, size_t max_points,
                 const std::array<double, 4>* window) {
    const auto inside = [&](double px, double py) {
      if (window == nullptr) return true;
      const auto& w = *window;  // x0, y0, x1, y1 in pixels
      const double mx = (w[2] - w[0]) / 2, my = (w[3] - w[1]) / 2;
      return px >= w[0] - mx && px <= w[2] + mx && py >= w[1] - my && py <= w[3] + my;
    };
    const auto project = [&](const Vec3& p, double* px, double* py) {
      *px = x.Map(Dot(projection_.u, p));
      *py = y.Map(Dot(projection_.v, p));
    };
    const std::vector<Vec3>& commanded = data_.commanded_points_mm;
    // Commanded segments crossing the window are drawn whole (clipped), so each segment
    // with an end near the window keeps both ends.
    const std::string commanded_d = DecimatedPath(
        commanded.size(),
        [&](size_t i, double* px, double* py) {
          if (!Usable3(commanded[i])) return Visit::kSkip;
          project(commanded[i], px, py);
          if (window == nullptr) return Visit::kDraw;
          for (size_t k : {i, i - 1, i + 1}) {
            if (k >= commanded.size() || !Usable3(commanded[k])) continue;
            double qx, qy;
            project(commanded[k], &qx, &qy);
            if (inside(qx, qy)) return Visit::kDraw;
          }
          return Visit::kBreak;
        },
        max_points);
    const auto sample_visit = [&](bool blend_only) {
      return [&, blend_only](size_t i, double* px, double* py) {
        const std::array<double, 2>& p = uv_[i];
        if (std::isnan(p[0])) return Visit::kSkip;
        *px = x.Map(p[0]);
        *py = y.Map(p[1]);
        if (!inside(*px, *py)) return Visit::kBreak;
        return !blend_only || in_blend_[i] ? Visit::kDraw : Visit::kBreak;
      };
    };
    const std::string blend_d = DecimatedPath(ordered_.size(), sample_visit(true), max_points);
    const std::string sample_d = DecimatedPath(ordered_.size(), sample_visit(false), max_points);
    svg_.Raw(
        absl::StrCat("<g clip-path=\"", clip,
                     "\" fill=\"none\" stroke-linejoin=\"round\" stroke-linecap=\"round\">\n"));
    if (!blend_d.empty()) {
      absl::StrAppend(&svg_.out(), "<path d=\"", blend_d, "\" stroke=\"", kBlendColor,
                      "\" stroke-width=\"6\" stroke-opacity=\"0.45\"/>\n");
    }
    if (!commanded_d.empty()) {
      absl::StrAppend(&svg_.out(), "<path d=\"", commanded_d, "\" stroke=\"", kCommandColor,
                      "\" stroke-width=\"1\"/>\n");
    }
    if (!sample_d.empty()) {
      absl::StrAppend(&svg_.out(), "<path d=\"", sample_d, "\" stroke=\"", kPathColor,
                      "\" stroke-width=\"1.4\"/>\n");
    }
    svg_.Raw("</g>\n");
  }

  // The sample nearest in time to t (ordered_ must not be empty).
  const PlotSample& NearestSample(double t) const {
    auto it = std::lower_bound(ordered_.begin(), ordered_.end(), t,
                               [](const PlotSample* s, double value) { return s->t_s < value; });
    if (it == ordered_.end()) return *ordered_.back();
    if (it != ordered_.begin() && t - (*(it - 1))->t_s < (*it)->t_s - t) --it;
    return **it;
  }

  // Event markers on the tip path at the sample nearest each event's start; errors first,
  // one marker per pixel and severity, at most kMaxMarkers. When not every event has a
  // marker of its own, a line under the panel says how many are shown (MarkerNote).
  void DrawMarkers(const Axis& x, const Axis& y, const std::string& clip, bool labels) {
    if (ordered_.empty() || data_.events.empty()) return;
    std::vector<std::pair<long, long>> seen;  // (severity, pixel key)
    size_t count = 0, beyond_cap = 0, shared = 0, placeless = 0;
    svg_.Raw(absl::StrCat("<g clip-path=\"", clip, "\" fill=\"none\" stroke-width=\"2\">\n"));
    std::string label_text;
    for (bool errors : {true, false}) {
      for (const PlotEvent& e : data_.events) {
        if (IsError(e) != errors) continue;
        if (count >= kMaxMarkers) {
          ++beyond_cap;
          continue;
        }
        const double t = Usable(e.start_s) ? e.start_s : e.end_s;
        if (!Usable(t)) {
          ++placeless;
          continue;
        }
        const PlotSample& s = NearestSample(t);
        const Vec3 p = SamplePoint(s);
        if (!Usable3(p)) {
          ++placeless;
          continue;
        }
        const double px = x.Map(Dot(projection_.u, p)), py = y.Map(Dot(projection_.v, p));
        const long key = std::lround(px) * 100000 + std::lround(py);
        const std::pair<long, long> id(errors ? 1 : 0, key);
        if (std::find(seen.begin(), seen.end(), id) != seen.end()) {
          ++shared;
          continue;
        }
        seen.push_back(id);
        ++count;
        absl::StrAppend(&svg_.out(), "<circle cx=\"", Px(px), "\" cy=\"", Px(py),
                        "\" r=\"5\" stroke=\"", errors ? kErrorColor : kWarningColor, "\"><title>",
                        Escape(e.kind), " (", Escape(e.severity), ") at ", Number(t), " s, move ",
                        e.move, ", line ", e.source_line, ": ", Escape(e.message),
                        "</title></circle>\n");
        if (labels) {
          absl::StrAppend(&label_text, "<text x=\"", Px(px + 7), "\" y=\"", Px(py - 6),
                          "\" fill=\"", errors ? kErrorColor : kWarningColor, "\">", Escape(e.kind),
                          "</text>\n");
        }
      }
    }
    svg_.Raw("</g>\n");
    if (!label_text.empty()) {
      svg_.Raw(absl::StrCat("<g clip-path=\"", clip, "\" font-size=\"10\" ", kHalo, ">\n",
                            label_text, "</g>\n"));
    }
    const std::string note = MarkerNote(data_.events.size(), count, beyond_cap, shared, placeless);
    if (!note.empty()) {
      svg_.Text(kLeft, kPathTop + kPathHeight + 50, note,
                "class=\"marker-note\" font-size=\"11\" fill=\"#a00\"");
    }
  }

  // The closest point to p on the commanded polyline (p itself when there is none).
  Vec3 ClosestOnPolyline(const Vec3& p) const {
    const std::vector<Vec3>& c = data_.commanded_points_mm;
    Vec3 best = p;
    double best_d = std::numeric_limits<double>::infinity();
    for (size_t i = 0; i < c.size(); ++i) {
      if (!Usable3(c[i])) continue;
      const Vec3& a = c[i];
      const Vec3 b = i + 1 < c.size() && Usable3(c[i + 1]) ? c[i + 1] : a;
      const Vec3 ab = {b[0] - a[0], b[1] - a[1], b[2] - a[2]};
      const Vec3 ap = {p[0] - a[0], p[1] - a[1], p[2] - a[2]};
      const double l2 = Dot(ab, ab);
      const double s = l2 > 0 ? std::clamp(Dot(ap, ab) / l2, 0.0, 1.0) : 0.0;
      const Vec3 q = {a[0] + s * ab[0], a[1] + s * ab[1], a[2] + s * ab[2]};
      const Vec3 d = {p[0] - q[0], p[1] - q[1], p[2] - q[2]};
      const double dd = Dot(d, d);
      if (dd < best_d) best_d = dd, best = q;
    }
    return best;
  }

  // The zoom on the worst corner: the blend sample with the largest deviation (any sample
  // when no blend deviates), framed by its blend.
  void DrawInset(const Axis& main_x, const Axis& main_y) {
    const double left = kInsetLeft, top = kPathTop, size = kInsetSize;
    const long worst = worst_;
    if (worst < 0) {
      DrawTitle(svg_, left, top, "Worst corner");
      svg_.Rect(left, top, size, size, "fill=\"none\" stroke=\"#888\"");
      svg_.Text(left + size / 2, top + size / 2, "no deviation to zoom on",
                "font-size=\"13\" fill=\"#999\" text-anchor=\"middle\"");
      return;
    }
    const PlotSample& w = *ordered_[worst];
    const Vec3 p = SamplePoint(w);
    const double pu = uv_[worst][0], pv = uv_[worst][1];
    // Frame: the blend around the worst sample, and at least a few deviations around it.
    Range u, v;
    u.Add(pu);
    v.Add(pv);
    if (w.in_blend) {
      for (long i = worst; i >= 0 && in_blend_[i]; --i) {
        u.Add(uv_[i][0]);
        v.Add(uv_[i][1]);
      }
      for (size_t i = static_cast<size_t>(worst); i < uv_.size() && in_blend_[i]; ++i) {
        u.Add(uv_[i][0]);
        v.Add(uv_[i][1]);
      }
    }
    double half = std::max(u.hi - u.lo, v.hi - v.lo) * 0.6;
    half = std::max(half, 4 * w.deviation_mm);
    // Never wider than the main view.
    half = std::min(half, (main_x.hi - main_x.lo) / 2);
    if (!(half > 0)) half = 1;
    const double cu = (u.lo + u.hi) / 2, cv = (v.lo + v.hi) / 2;
    const Axis x{cu - half, cu + half, left, left + size};
    const Axis y{cv - half, cv + half, top + size, top};
    DrawTitle(svg_, left, top, absl::StrCat("Worst corner, move ", w.move, " (zoom)"));
    DrawAxes(svg_, x, y, 5, 5);
    const std::string clip = svg_.Clip(left, top, size, size);
    const std::array<double, 4> window = {left, top, left + size, top + size};
    DrawPaths(x, y, clip, kMaxInsetPoints, &window);
    // The deviation: from the worst sample to the closest commanded point.
    const Vec3 q = ClosestOnPolyline(p);
    svg_.Raw(absl::StrCat("<g clip-path=\"", clip, "\">\n"));
    svg_.Line(x.Map(pu), y.Map(pv), x.Map(Dot(projection_.u, q)), y.Map(Dot(projection_.v, q)),
              absl::StrCat("stroke=\"", kErrorColor, "\" stroke-width=\"1.5\""));
    absl::StrAppend(&svg_.out(), "<circle cx=\"", Px(x.Map(pu)), "\" cy=\"", Px(y.Map(pv)),
                    "\" r=\"3\" fill=\"", kErrorColor, "\"/>\n</g>\n");
    std::string caption =
        absl::StrCat("deviation ", Number(w.deviation_mm), " mm at t = ", Number(w.t_s), " s");
    if (Usable(data_.tolerance_mm) && data_.tolerance_mm > 0) {
      absl::StrAppend(&caption, " (tolerance ", Number(data_.tolerance_mm), " mm)");
    }
    svg_.Text(left, top + size + 30, caption, "font-size=\"11\" fill=\"#222\"");
    svg_.Text(left, top + size + 44, absl::StrCat("axes in mm, same view as the tip path"),
              "font-size=\"11\" fill=\"#666\"");
    // Where the inset is on the main view.
    const double x0 = main_x.Map(x.lo), x1 = main_x.Map(x.hi);
    const double y0 = main_y.Map(y.hi), y1 = main_y.Map(y.lo);
    svg_.Rect(x0, y0, x1 - x0, y1 - y0,
              "fill=\"none\" stroke=\"#555\" stroke-width=\"1\" stroke-dasharray=\"3 3\"");
  }

  const PlotData& data_;
  std::vector<const PlotSample*> ordered_;  // samples with a usable time, in time order
  std::array<std::string, kPlotJoints> joint_names_;
  Axis time_;
  std::array<std::vector<CurvePoint>, kCurveCount> curves_;  // decimated time curves
  // Tip positions of ordered_ in the projection plane [mm] (NaN when not usable), and
  // whether each is in a blend.
  std::vector<std::array<double, 2>> uv_;
  std::vector<bool> in_blend_;
  long worst_ = -1;  // index into ordered_ of the worst corner's sample, −1: none
  std::vector<Band> error_bands_, warning_bands_, blend_bands_;
  Projection projection_;
  Svg svg_;
  double legend_y_ = 0;
};

std::string RenderSvgElement(const PlotData& data) { return Plotter(data).Render(); }

std::string EventsTable(const PlotData& data) {
  std::string out = absl::StrCat("<h2>Events (", data.events.size(), ")</h2>\n");
  if (data.events.empty()) {
    absl::StrAppend(&out, "<p>No events.</p>\n");
    return out;
  }
  absl::StrAppend(&out,
                  "<table>\n<tr><th>kind</th><th>severity</th><th>start [s]</th>"
                  "<th>end [s]</th><th>move</th><th>line</th><th>message</th></tr>\n");
  size_t rows = 0;
  for (const PlotEvent& e : data.events) {
    if (rows++ == kMaxTableRows) break;
    absl::StrAppend(&out, "<tr class=\"", IsError(e) ? "error" : "warning", "\"><td>",
                    Escape(e.kind), "</td><td>", Escape(e.severity), "</td><td class=\"n\">",
                    Number(e.start_s, 6), "</td><td class=\"n\">", Number(e.end_s, 6),
                    "</td><td class=\"n\">", e.move, "</td><td class=\"n\">", e.source_line,
                    "</td><td>", Escape(e.message, 500), "</td></tr>\n");
  }
  absl::StrAppend(&out, "</table>\n");
  if (data.events.size() > kMaxTableRows) {
    absl::StrAppend(&out, "<p>", data.events.size() - kMaxTableRows,
                    " more events are not listed.</p>\n");
  }
  return out;
}

bool EndsWith(const std::string& s, absl::string_view suffix) {
  return s.size() >= suffix.size() &&
         absl::AsciiStrToLower(s.substr(s.size() - suffix.size())) == suffix;
}

}  // namespace

std::string RenderSvg(const PlotData& data) {
  return absl::StrCat("<?xml version=\"1.0\" encoding=\"UTF-8\"?>\n", RenderSvgElement(data));
}

namespace {

// The report's warnings (the cell's default or estimated limits, the program's), one
// paragraph each above the plot.
std::string WarningsHtml(const PlotData& data) {
  std::string out;
  for (const std::string& warning : data.warnings) {
    absl::StrAppend(&out, "<p class=\"warning\">warning: ", Escape(warning, 2000), "</p>\n");
  }
  return out;
}

}  // namespace

std::string RenderHtml(const PlotData& data) {
  const std::string title = Escape(data.title.empty() ? "cellpath trajectory" : data.title);
  return absl::StrCat(
      "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\"/>\n<title>", title,
      "</title>\n<style>\nbody{font-family:sans-serif;margin:16px;color:#222}\n"
      "table{border-collapse:collapse;font-size:13px}\n"
      "th,td{border:1px solid #ccc;padding:2px 6px;text-align:left;vertical-align:top}\n"
      "td.n{text-align:right;font-variant-numeric:tabular-nums}\n"
      "tr.error td:first-child{color:#d62728}\ntr.warning td:first-child{color:#ff7f0e}\n"
      "p.warning{color:#b35900}\n"
      "</style>\n</head>\n<body>\n",
      WarningsHtml(data), "<div>\n", RenderSvgElement(data), "</div>\n", EventsTable(data),
      "</body>\n</html>\n");
}

absl::Status WritePlot(const PlotData& data, const std::string& path) {
  std::string content;
  if (EndsWith(path, ".svg")) {
    content = RenderSvg(data);
  } else if (EndsWith(path, ".html") || EndsWith(path, ".htm")) {
    content = RenderHtml(data);
  } else {
    return absl::InvalidArgumentError(
        absl::StrCat("plot path '", path, "' must end in .svg, .html or .htm"));
  }
  FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) {
    return absl::ErrnoToStatus(errno, absl::StrCat("cannot write plot '", path, "'"));
  }
  const bool written = std::fwrite(content.data(), 1, content.size(), f) == content.size();
  const int close_errno = std::fclose(f) == 0 ? 0 : errno;
  if (!written || close_errno != 0) {
    return absl::ErrnoToStatus(close_errno != 0 ? close_errno : EIO,
                               absl::StrCat("cannot write plot '", path, "'"));
  }
  return absl::OkStatus();
}

}  // namespace cellpath::client
