#pragma once
// What the cell is made of, as the physics sees it: the surfaces' materials, the geometry, the
// bottom wall's mode and the walls' names (docs/model.md). The configuration (engine/scene/config.hpp)
// holds these; the physics needs nothing else of it.
#include <array>
#include <string_view>

namespace shearcell {

// Material of a contact surface: normal restitution eps (at |v_n| >= v0), friction mu,
// rolling tangential restitution beta0, and the velocity scale v0 of e(v_n) (in <d>/s).
struct Material {
  double epsilon = 0.6;
  double mu = 0.5;
  double beta0 = 0.35;
  double v0 = 100.0;
  bool operator==(const Material&) const = default;
};

enum class Geometry { couette, periodic };
enum class BottomMode { fixed, oscillating, stress };
enum class WallId : int { top = 0, bottom = 1, inner = 2, outer = 3 };

// The names used in the INI file and the run file ("couette", "oscillating", "top", ...).
inline constexpr std::array<std::string_view, 2> geometry_names{"couette", "periodic"};
inline constexpr std::array<std::string_view, 3> bottom_mode_names{"fixed", "oscillating", "stress"};
inline constexpr std::array<std::string_view, 4> wall_names{"top", "bottom", "inner", "outer"};
inline std::string_view geometry_name(Geometry g) { return geometry_names[static_cast<int>(g)]; }
inline std::string_view bottom_mode_name(BottomMode m) { return bottom_mode_names[static_cast<int>(m)]; }
inline std::string_view wall_name(WallId w) { return wall_names[static_cast<int>(w)]; }

}  // namespace shearcell
