#include "wcs/policy/water_fill_head.h"

#include <string>

#include "wcs/common/check.h"
#include "wcs/policy/myopic_optimal.h"

namespace wcs::policy {

void WaterFillPower(const Eigen::Ref<const Matrix>& logits, const Eigen::Ref<const Matrix>& h, double p_max,
                    Eigen::Ref<Matrix> p) {
  const Eigen::Index m = logits.rows(), N = logits.cols();
  WCS_CHECK(m > 0 && h.rows() == m && h.cols() == N && p.rows() == m && p.cols() == N,
            "water-fill: logits " << m << " x " << N << ", fading " << h.rows() << " x " << h.cols() << ", powers "
                                  << p.rows() << " x " << p.cols());
  // Gains exp(a - max a) in (0, 1]: no overflow for any finite logits (a gain that underflows to
  // 0 is a plant the water-filling leaves out, as its limit does).
  thread_local Matrix gains;
  gains.resize(m, N);
  for (Eigen::Index n = 0; n < N; ++n) {
    if (!logits.col(n).allFinite())
      throw NumericalError("water-fill: column " + std::to_string(n) + " of the logits is not finite");
    gains.col(n) = (logits.col(n).array() - logits.col(n).maxCoeff()).exp();
  }
  MyopicOptimalPolicy::WaterFillColumns(h.data(), h.outerStride(), gains.data(), gains.outerStride(),
                                        static_cast<int>(m), static_cast<int>(N), p_max, p.data(), p.outerStride());
}

}  // namespace wcs::policy
