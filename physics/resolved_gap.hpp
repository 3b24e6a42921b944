#pragma once
// A contact function searched with its approach speed reduced by the resolution of the speeds
// involved (flight::resolution): an approach slower than the velocities' round-off is no
// approach, since the collision could not reverse it and the particle would be "collided now"
// again and again at the same instant. Everything else is earliest_contact's.
#include <optional>

#include "physics/contact_functions.hpp"
#include "physics/free_flight.hpp"

namespace shearcell {

template <class Gap>
struct ResolvedGap {
  const Gap& gap;
  double bias;  // <d>/s, >= 0
  GapSample operator()(double s) const {
    GapSample x = gap(s);
    x.slope += bias;
    return x;
  }
};

// speed_scale: the largest speed entering the gap's slope (particle and surface), <d>/s.
template <class Gap>
std::optional<double> earliest_resolved_contact(const Gap& gap, double speed_scale, double s_lo,
                                                double s_hi, double tolerance) {
  const GapBounds b = gap.bounds();
  const double bias = flight::resolution * speed_scale;
  return earliest_root(ResolvedGap<Gap>{gap, bias}, s_lo, s_hi, b.slope + bias, b.curvature, tolerance);
}

}  // namespace shearcell
