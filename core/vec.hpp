#pragma once
// Small fixed-size vectors: Eigen's, under one name.
#include <Eigen/Core>
#include <Eigen/Geometry>

namespace shearcell {
using Vec3 = Eigen::Vector3d;
}
