#pragma once
// The periodic cuboid (the validation and benchmark scene): no walls; pairs meet through the
// minimum image, the stored positions wrap at the box's faces (the neighbour schemes' cell
// events). An event loop's Boundary (event_loop.hpp).
#include <cstddef>
#include <string>

#include "core/error.hpp"
#include "core/vec.hpp"
#include "engine/scheduler/pair_scan.hpp"
#include "engine/scene/scene.hpp"
#include "engine/scheduler/event.hpp"

namespace shearcell {

class PeriodicBox {
 public:
  static constexpr bool periodic = true;
  // No contact found by a root search, so no flight window; no controller.
  static constexpr bool needs_window = false;
  static constexpr bool controlled = false;

  PeriodicBox(const Scene& scene, std::size_t particles) : box_(scene.box), half_box_(0.5 * scene.box) {
    if (particles >= (std::size_t{1} << (32 - kImageBits)))
      throw InputError("particles.n = " + std::to_string(particles) + ": a periodic box holds at most " +
                       std::to_string((std::size_t{1} << (32 - kImageBits)) - 1) + " particles");
  }

  const Vec3& box() const { return box_; }
  void executing(EventKind) {}
  // The separation of a pair at contact, folded to the nearest image.
  void nearest_image(Vec3& d) const {
    for (int a = 0; a < 3; ++a) {
      if (d[a] > half_box_[a]) d[a] -= box_[a];
      else if (d[a] < -half_box_[a]) d[a] += box_[a];
    }
  }

 private:
  Vec3 box_, half_box_;
};

}  // namespace shearcell
