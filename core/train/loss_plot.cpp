#include "train/loss_plot.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <functional>
#include <sstream>

#include "io/atomic_file.h"

namespace imos::train {

namespace {

constexpr double kW = 720, kPanelH = 220, kLeft = 70, kRight = 20, kTop = 40, kGap = 50;

std::string fmt(double v) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", v);
  return b;
}

// One panel: series drawn as polylines over epochs, y linear or log10.
void panel(std::ostringstream& s, double y0, const std::vector<EpochPoint>& pts, const std::string& label, bool logy,
           const std::vector<std::pair<std::string, std::function<double(const EpochPoint&)>>>& series,
           const std::vector<std::string>& colors) {
  const double x1 = kW - kRight, y1 = y0 + kPanelH;
  double lo = 1e300, hi = -1e300;
  for (const auto& p : pts)
    for (const auto& [name, get] : series) {
      const double v = get(p);
      if (!std::isfinite(v) || (logy && v <= 0)) continue;
      lo = std::min(lo, logy ? std::log10(v) : v);
      hi = std::max(hi, logy ? std::log10(v) : v);
    }
  if (lo > hi) lo = 0, hi = 1;
  if (hi - lo < 1e-9) hi = lo + 1;
  const int E = pts.empty() ? 1 : pts.back().epoch;
  auto X = [&](double e) { return kLeft + (x1 - kLeft) * (E > 1 ? (e - 1) / (E - 1) : 0.5); };
  auto Y = [&](double v) { return y1 - (y1 - y0) * ((logy ? std::log10(v) : v) - lo) / (hi - lo); };
  // Teacher-forced epochs shaded.
  int last_teacher = 0;
  for (const auto& p : pts)
    if (p.teacher) last_teacher = p.epoch;
  if (last_teacher > 0)
    s << "<rect x='" << kLeft << "' y='" << y0 << "' width='" << X(last_teacher) - kLeft << "' height='" << kPanelH
      << "' fill='#eee'/>\n";
  s << "<rect x='" << kLeft << "' y='" << y0 << "' width='" << x1 - kLeft << "' height='" << kPanelH
    << "' fill='none' stroke='#444'/>\n";
  for (int i = 0; i <= 4; ++i) {
    const double v = lo + (hi - lo) * i / 4.0, yy = y1 - kPanelH * i / 4.0;
    s << "<text x='" << kLeft - 6 << "' y='" << yy + 4 << "' font-size='11' text-anchor='end'>"
      << fmt(logy ? std::pow(10.0, v) : v) << "</text>\n";
  }
  s << "<text x='" << kLeft - 55 << "' y='" << y0 + kPanelH / 2 << "' font-size='12' transform='rotate(-90 "
    << kLeft - 55 << " " << y0 + kPanelH / 2 << ")' text-anchor='middle'>" << label << "</text>\n";
  for (size_t k = 0; k < series.size(); ++k) {
    s << "<polyline fill='none' stroke='" << colors[k] << "' stroke-width='1.8' points='";
    for (const auto& p : pts) {
      const double v = series[k].second(p);
      if (std::isfinite(v) && (!logy || v > 0)) s << X(p.epoch) << "," << Y(v) << " ";
    }
    s << "'/>\n<text x='" << x1 - 150 << "' y='" << y0 + 16 + 14 * k << "' font-size='12' fill='" << colors[k] << "'>"
      << series[k].first << "</text>\n";
  }
  s << "<text x='" << (kLeft + x1) / 2 << "' y='" << y1 + 16 << "' font-size='11' text-anchor='middle'>epoch (1.."
    << E << ")</text>\n";
}

}  // namespace

std::string loss_plot_svg(const std::vector<EpochPoint>& pts, const std::string& title) {
  const double H = kTop + 2 * kPanelH + kGap + 30;
  std::ostringstream s;
  s << "<svg xmlns='http://www.w3.org/2000/svg' width='" << kW << "' height='" << H << "' font-family='sans-serif'>\n"
    << "<rect width='100%' height='100%' fill='white'/>\n"
    << "<text x='" << kW / 2 << "' y='22' font-size='14' text-anchor='middle'>" << title << "</text>\n";
  panel(s, kTop, pts, "loss (log)", true,
        {{"train loss", [](const EpochPoint& p) { return p.train_loss; }},
         {"val loss (rollout)", [](const EpochPoint& p) { return p.val_loss; }}},
        {"#1f77b4", "#d62728"});
  panel(s, kTop + kPanelH + kGap, pts, "val MPJPE mm (log)", true,
        {{"val MPJPE, joints 0-21", [](const EpochPoint& p) { return p.val_mpjpe_mm; }}}, {"#2ca02c"});
  s << "</svg>\n";
  return s.str();
}

void write_loss_plot(const std::string& path, const std::vector<EpochPoint>& pts, const std::string& title) {
  const std::string svg = loss_plot_svg(pts, title);
  io::write_file_atomically(path, svg.data(), svg.size());
}

}  // namespace imos::train
