#include "wcs/plants/plant.h"

#include "wcs/common/check.h"

namespace wcs::plants {

void Plant::Jacobian(const double*, const double*, Matrix&, Matrix&) const {
  WCS_CHECK(false, "plant model '" << model() << "' has no analytic Jacobian");
}

Vector Plant::Evaluate(const Vector& x, const Vector& u) const {
  WCS_CHECK(x.size() == state_dim(), "expected a state of size " << state_dim() << ", got " << x.size());
  WCS_CHECK(u.size() == input_dim(), "expected an input of size " << input_dim() << ", got " << u.size());
  Vector dx(state_dim());
  Rhs(x.data(), u.data(), dx.data());
  return dx;
}

void Plant::RhsBatch(int count, const double* x, int x_stride, const double* u, int u_stride, double* dx,
                     int dx_stride) const {
  for (int c = 0; c < count; ++c)
    Rhs(x + static_cast<std::size_t>(c) * x_stride, u + static_cast<std::size_t>(c) * u_stride,
        dx + static_cast<std::size_t>(c) * dx_stride);
}

void Plant::SetOperatingPoint(Vector x_op, Vector u_op) {
  WCS_CHECK(x_op.size() == state_dim(), "operating point x*: expected " << state_dim() << " entries, got " << x_op.size());
  WCS_CHECK(u_op.size() == input_dim(), "operating point u*: expected " << input_dim() << " entries, got " << u_op.size());
  x_op_ = std::move(x_op);
  u_op_ = std::move(u_op);
}

}  // namespace wcs::plants
