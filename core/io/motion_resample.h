// Resampling a Motion in time: rotations by slerp (per joint, shortest arc), translations
// linearly, never integer strides (docs/architecture.md: "a motion carries its own fps").
#ifndef IMOS_IO_MOTION_RESAMPLE_H_
#define IMOS_IO_MOTION_RESAMPLE_H_

#include "io/motion.h"

namespace imos {

/// `m` at `fps` frames per second. The source spans D = (F-1)/m.fps seconds; with `seconds` > 0
/// the motion is also retimed to last `seconds` (played faster or slower), else it keeps D.
/// Output frame i samples source time i/fps * D/duration; frames = round(duration * fps) + 1.
/// Poses and the object rotation are slerped, transl and the object translation interpolated
/// linearly, contact taken from the nearer source frame. Throws std::invalid_argument for a
/// non-positive fps or a motion of fewer than 2 frames; labels, betas and seed are kept.
Motion resample_motion(const Motion& m, double fps, double seconds = 0);

}  // namespace imos

#endif  // IMOS_IO_MOTION_RESAMPLE_H_
