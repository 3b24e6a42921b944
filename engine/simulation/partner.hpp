#pragma once
// What a particle collides with: another particle, one of the cell's walls, or one of the top
// wall's glued particles (for the collapse guards and the engine's messages).
#include <cstdint>
#include <string>

#include "engine/scene/config.hpp"

namespace shearcell {

struct Partner {
  enum class Kind : std::uint8_t { particle, wall, glued };
  Kind kind = Kind::particle;
  std::int32_t index = 0;  // the particle's or glued particle's id, or the WallId

  static Partner particle(std::int32_t j) { return {Kind::particle, j}; }
  static Partner wall(WallId w) { return {Kind::wall, static_cast<std::int32_t>(w)}; }
  static Partner glued(std::int32_t g) { return {Kind::glued, g}; }

  // "particle 12", "outer wall", "glued particle 3".
  std::string name() const;
  // "pair", "wall", "glued": the kind of collision with it.
  const char* collision() const;
};

}  // namespace shearcell
