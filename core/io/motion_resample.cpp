#include "io/motion_resample.h"

#include <cmath>
#include <stdexcept>
#include <string>

#include "math/rotation.h"

namespace imos {

Motion resample_motion(const Motion& m, double fps, double seconds) {
  const int F = m.num_frames();
  if (!(fps > 0) || !std::isfinite(fps)) throw std::invalid_argument("fps: expected a positive rate, got " + std::to_string(fps));
  if (F < 2) throw std::invalid_argument("resample: the motion has " + std::to_string(F) + " frame(s), need 2");
  if (!(m.fps > 0)) throw std::invalid_argument("resample: the motion's own fps is not positive");
  const double source = (F - 1) / double(m.fps);
  const double duration = seconds > 0 ? seconds : source;
  const int N = static_cast<int>(std::lround(duration * fps)) + 1;

  // Per source frame: quaternions of the 55 joints and of the object, (F*55, 4) and (F, 4).
  const Eigen::Map<const RowMatrixX3f> aa(m.poses.data(), static_cast<Eigen::Index>(F) * kNumJoints, 3);
  const RowMatrixX4f q = math::quaternions_from_axis_angles(aa);
  const RowMatrixX4f qo = math::quaternions_from_matrices(m.object_rotation);

  Motion out = m;
  out.fps = static_cast<float>(fps);
  out.poses.resize(N, 3 * kNumJoints);
  out.transl.resize(N, 3);
  out.object_rotation.resize(N, 9);
  out.object_translation.resize(N, 3);
  out.contact.resize(N, 2);
  RowMatrixX4f q0(kNumJoints, 4), q1(kNumJoints, 4), qo0(1, 4), qo1(1, 4);
  for (int i = 0; i < N; ++i) {
    // Source time in frames; the last output frame lands exactly on the last source frame.
    const double s = N > 1 ? double(i) / (N - 1) * (F - 1) : 0.0;
    const int a = std::min(static_cast<int>(std::floor(s)), F - 2);
    const float w = static_cast<float>(s - a);
    q0 = q.middleRows(static_cast<Eigen::Index>(a) * kNumJoints, kNumJoints);
    q1 = q.middleRows(static_cast<Eigen::Index>(a + 1) * kNumJoints, kNumJoints);
    const RowMatrixX4f qi = math::slerp(q0, q1, Eigen::VectorXf::Constant(kNumJoints, w));
    const RowMatrixX3f ri = math::axis_angles_from_quaternions(qi);
    out.poses.row(i) = Eigen::Map<const Eigen::RowVectorXf>(ri.data(), 3 * kNumJoints);
    out.transl.row(i) = (1 - w) * m.transl.row(a) + w * m.transl.row(a + 1);
    qo0 = qo.row(a);
    qo1 = qo.row(a + 1);
    const RowMatrixX9f Ro = math::matrices_from_quaternions(math::slerp(qo0, qo1, Eigen::VectorXf::Constant(1, w)));
    out.object_rotation.row(i) = Ro.row(0);
    out.object_translation.row(i) = (1 - w) * m.object_translation.row(a) + w * m.object_translation.row(a + 1);
    out.contact.row(i) = m.contact.row(w < 0.5f ? a : a + 1);
  }
  return out;
}

}  // namespace imos
