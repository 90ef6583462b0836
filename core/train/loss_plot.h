// The loss curve of a training run as a small self-contained SVG (no plotting library on the
// machine): training and validation loss on a log axis, and the validation MPJPE, per epoch.
#ifndef IMOS_TRAIN_LOSS_PLOT_H_
#define IMOS_TRAIN_LOSS_PLOT_H_

#include <string>
#include <vector>

namespace imos::train {

struct EpochPoint {
  int epoch = 0;
  double train_loss = 0, val_loss = 0, val_mpjpe_mm = 0;
  bool teacher = false;  ///< a teacher-forced epoch (shaded)
};

/// SVG text of the two panels for `points` (in epoch order); `title` goes on top.
std::string loss_plot_svg(const std::vector<EpochPoint>& points, const std::string& title);
/// Writes loss_plot_svg() to `path` atomically; throws IoError when it cannot.
void write_loss_plot(const std::string& path, const std::vector<EpochPoint>& points, const std::string& title);

}  // namespace imos::train

#endif  // IMOS_TRAIN_LOSS_PLOT_H_
