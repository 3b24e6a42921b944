#include "engine/init/initial_state.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <iomanip>
#include <iostream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <utility>
#include <vector>

#include "core/error.hpp"
#include "core/units.hpp"
#include "engine/scheduler/cell_grid.hpp"

namespace shearcell {

std::vector<double> draw_diameters(const Config& c, Rng& rng) {
  std::vector<double> d(static_cast<std::size_t>(c.particles.n));
  for (double& x : d) x = c.particles.d_min == c.particles.d_max ? c.particles.d_min
                                                                  : rng.uniform(c.particles.d_min, c.particles.d_max);
  return d;
}

namespace {

constexpr double kMargin = 1e-6;      // the relaxation's inflation: gaps >= kMargin / 2 afterwards
constexpr double kOpenMargin = 1e-2;  // the second relaxation's, for a nearly jammed packing
constexpr long kMaxSteps = 200000;    // the first relaxation's steps

// A line on stderr while the first relaxation takes long: after 2 s, then every 5 s (a packing near
// the packer's reach in a small cell can take minutes before it converges or gives up). The second
// relaxation of a nearly jammed packing (open_gaps) has a budget of seconds and gives up silently.
// Test hook: SHEARCELL_TEST_PROGRESS_AFTER_S replaces the 2 s.
class Progress {
 public:
  Progress(std::size_t n, double fraction, bool on) : n_(n), fraction_(fraction), on_(on) {
    if (const char* after = std::getenv("SHEARCELL_TEST_PROGRESS_AFTER_S")) next_ = std::atof(after);
  }
  void step(long step, long max_steps, double overlap) {
    if (!on_ || (step & 63) != 0) return;
    const double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    if (elapsed < next_) return;
    next_ = elapsed + 5.0;
    std::ostringstream m;
    m.precision(3);
    m << "shearcell: packing " << n_ << " particles at a volume fraction of " << fraction_ << ": relaxation step "
      << step << " of at most " << max_steps << ", largest overlap " << overlap << " <d> (" << std::fixed
      << std::setprecision(0) << elapsed << " s)\n";
    std::cerr << m.str();
  }

 private:
  std::size_t n_;
  double fraction_;
  bool on_;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
  double next_ = 2.0;
};

// Randomised lattice sites relaxed to zero overlap (FIRE) in the scene's container.
class Packer {
 public:
  Packer(const Scene& s, const std::vector<double>& d) : s_(s), n_(d.size()) {
    radius_.resize(n_);
    for (std::size_t i = 0; i < n_; ++i) radius_[i] = 0.5 * d[i];
    periodic_ = s.geometry == Geometry::periodic;
    if (periodic_) {
      lo_ = Vec3::Zero();
      hi_ = s.box;
    } else {
      lo_ = Vec3(-s.r_outer, s.y_bottom_start, -s.r_outer);
      hi_ = Vec3(s.r_outer, s.y_top, s.r_outer);
    }
    grid_ = CellGrid(lo_, hi_, s.d_max, {periodic_, periodic_, periodic_});
    grid_.resize_particles(n_);
  }

  // Lattice sites inside the container for spheres of diameter `spacing`; the N needed are
  // chosen at random. Returns the spacing used.
  double place_on_lattice(Rng& rng) {
    std::vector<Vec3> sites;
    double spacing = s_.d_max;
    for (int attempt = 0; attempt < 200; ++attempt) {
      sites = lattice(spacing);
      if (sites.size() >= n_) break;
      spacing *= 0.98;
    }
    if (sites.size() < n_) {
      std::ostringstream m;
      m << "infeasible packing: cannot place " << n_ << " particles in the cell (at most "
        << sites.size() << " lattice sites fit)";
      throw InputError(m.str());
    }
    // Fisher–Yates with the run's generator: a random choice of sites.
    for (std::size_t k = sites.size() - 1; k > 0; --k) {
      const std::size_t j = static_cast<std::size_t>(rng.uniform() * static_cast<double>(k + 1));
      std::swap(sites[k], sites[std::min(j, k)]);
    }
    pos_.assign(sites.begin(), sites.begin() + static_cast<std::ptrdiff_t>(n_));
    order_in_space(pos_);
    cell_.resize(n_);
    for (std::size_t i = 0; i < n_; ++i) {
      cell_[i] = grid_.cell_of(pos_[i]);
      grid_.insert(static_cast<std::int32_t>(i), cell_[i]);
    }
    return spacing;
  }

  // The chosen sites in Z (Morton) order of a grid of spacing d_max: particles near in space
  // get near ids, so the engine's particles, queue and neighbour lists are read from nearby
  // memory (at N = 10^6 a random order makes every candidate a cache miss). The sites are a
  // random choice and the diameters are independent draws, so the order changes no statistics.
  void order_in_space(std::vector<Vec3>& sites) const {
    std::vector<std::pair<std::uint64_t, std::uint32_t>> key(sites.size());
    for (std::size_t k = 0; k < sites.size(); ++k) {
      std::uint64_t code = 0;
      for (int a = 0; a < 3; ++a) {
        const double u = std::floor((sites[k][a] - lo_[a]) / s_.d_max);
        const std::uint64_t q = u <= 0.0 ? 0 : std::min<std::uint64_t>(static_cast<std::uint64_t>(u), (1u << 21) - 1);
        for (int b = 0; b < 21; ++b) code |= (q >> b & 1u) << (3 * b + a);
      }
      key[k] = {code, static_cast<std::uint32_t>(k)};
    }
    std::sort(key.begin(), key.end());
    std::vector<Vec3> sorted(sites.size());
    for (std::size_t k = 0; k < sites.size(); ++k) sorted[k] = sites[key[k].second];
    sites.swap(sorted);
  }

  // Push the full-size spheres apart: FIRE minimisation (Bitzek et al. 2006) of the harmonic
  // overlap energy of spheres inflated by a relative margin, from the randomised lattice. Below
  // jamming it reaches zero overlap, which leaves every true gap >= margin * contact distance.
  long relax(Rng& rng, double spacing) {
    randomise(rng, spacing);
    return minimise();
  }

  // The random displacement of the lattice sites (all the generator's draws of relax).
  void randomise(Rng& rng, double spacing) {
    for (Vec3& p : pos_) p += 0.25 * spacing * Vec3(rng.uniform(-1, 1), rng.uniform(-1, 1), rng.uniform(-1, 1));
    for (std::size_t i = 0; i < n_; ++i) wrap_or_clamp(pos_[i], i);
  }

  // Fixed spheres the particles must keep clear of (glued particles); none by default.
  void set_obstacles(std::vector<Obstacle> obstacles) {
    obstacles_ = std::move(obstacles);
    obstacle_radius_max_ = 0.0;
    for (const Obstacle& o : obstacles_) obstacle_radius_max_ = std::max(obstacle_radius_max_, o.radius);
  }

  // The deterministic part of relax (no random draws).
  // Relaxes the spheres inflated by 1 + margin until their overlaps are below half the margin;
  // returns the steps taken, or after max_steps throws InputError (fail) or returns -1 with the
  // positions wherever the relaxation got to.
  long minimise(double margin = kMargin, long max_steps = kMaxSteps, bool fail = true) {
    Progress progress(n_, target_fraction(), fail);
    const double inflate = 1.0 + margin;
    const double accept = 0.5 * margin * 2.0 * *std::min_element(radius_.begin(), radius_.end());
    std::vector<Vec3> vel(n_, Vec3::Zero()), force(n_);
    double dt = 0.02, alpha = 0.1;
    const double dt_max = 0.2;
    int positive = 0;
    double overlap = 0.0;
    for (long step = 0; step < max_steps; ++step) {
      overlap = forces(force, inflate);
      // Done when the inflated spheres overlap by less than half the margin: the true spheres
      // are then apart by at least half the margin (forces of 1e-16 cannot resolve the rest).
      if (overlap <= accept) return step;
      progress.step(step, max_steps, overlap);
      double power = 0.0, v2 = 0.0, f2 = 0.0;
      for (std::size_t i = 0; i < n_; ++i) {
        power += force[i].dot(vel[i]);
        v2 += vel[i].squaredNorm();
        f2 += force[i].squaredNorm();
      }
      if (power > 0.0) {
        const double mix = f2 > 0.0 ? alpha * std::sqrt(v2 / f2) : 0.0;
        for (std::size_t i = 0; i < n_; ++i) vel[i] = (1.0 - alpha) * vel[i] + mix * force[i];
        if (++positive > 5) {
          dt = std::min(1.1 * dt, dt_max);
          alpha *= 0.99;
        }
      } else {
        for (Vec3& v : vel) v.setZero();
        dt *= 0.5;
        alpha = 0.1;
        positive = 0;
      }
      for (std::size_t i = 0; i < n_; ++i) {
        vel[i] += dt * force[i];
        pos_[i] += dt * vel[i];
        wrap_or_clamp(pos_[i], i);
      }
    }
    if (!fail) return -1;
    std::ostringstream m;
    m.precision(3);
    m << "infeasible packing: cannot remove the overlaps at volume fraction " << target_fraction()
      << " (largest remaining overlap " << overlap << " <d> after " << max_steps
      << " relaxation steps); lower cell.nu or raise cell.height";
    throw InputError(m.str());
  }

  // A packing the relaxation left nearly jammed (more than kNearlyJammed neighbours per sphere
  // within kNearContactGap, which happens in the default cell from nu ~ 0.53) is relaxed again
  // from there with the spheres inflated by kOpenMargin, so that its near contacts become gaps of
  // at least kOpenMargin / 2 of a contact distance: at nu = 0.55 (3.5 neighbours per sphere)
  // such a start ran 0.02 s in 1e5 events where the first packing did not get there in 60 s of
  // CPU; margins of 1e-3 to 5e-3 did not help. If that relaxation does not converge within
  // 20000 steps and 4e7 sphere-steps (~2000 steps are needed at 0.55 with N = 2000; none is tried
  // above N = 40000), the first packing stays. A packing that is not nearly jammed is untouched.
  void open_gaps(std::vector<Particle>& out) {
    for (std::size_t i = 0; i < out.size(); ++i) out[i].r = pos_[i];
    if (!(near_contacts_per_sphere(s_, out, out.empty() ? 0.0 : out[0].t, kNearContactGap) > kNearlyJammed)) return;
    const long budget = std::min(20000L, static_cast<long>(4e7 / static_cast<double>(n_)));
    if (budget < 1000) return;
    std::vector<Vec3> first = pos_;
    if (minimise(kOpenMargin, budget, false) < 0) {
      pos_ = std::move(first);
      return;
    }
    for (std::size_t i = 0; i < out.size(); ++i) out[i].r = pos_[i];
  }

  const std::vector<Vec3>& positions() const { return pos_; }
  const std::vector<std::int32_t>& cells() const { return cell_; }
  // Start from given positions instead of a lattice (relax_positions).
  void set_positions(std::vector<Vec3> positions) {
    pos_ = std::move(positions);
    cell_.assign(n_, 0);
  }

 private:
  std::vector<Vec3> lattice(double spacing) const {
    std::vector<Vec3> out;
    if (periodic_) {
      int m[3];
      for (int a = 0; a < 3; ++a) m[a] = static_cast<int>(std::floor(s_.box[a] / spacing));
      for (int i = 0; i < m[0]; ++i)
        for (int j = 0; j < m[1]; ++j)
          for (int k = 0; k < m[2]; ++k)
            out.emplace_back((i + 0.5) * s_.box[0] / m[0], (j + 0.5) * s_.box[1] / m[1], (k + 0.5) * s_.box[2] / m[2]);
      return out;
    }
    const double h = 0.5 * spacing;
    const double y0 = s_.y_bottom_start, height = s_.y_top - y0;
    const int ny = static_cast<int>(std::floor(height / spacing));
    const int nx = static_cast<int>(std::floor(2.0 * s_.r_outer / spacing));
    for (int j = 0; j < ny; ++j)
      for (int i = 0; i < nx; ++i)
        for (int k = 0; k < nx; ++k) {
          const Vec3 p(-s_.r_outer + (i + 0.5) * spacing, y0 + (j + 0.5) * height / ny, -s_.r_outer + (k + 0.5) * spacing);
          const double rho = std::hypot(p.x(), p.z());
          if (rho >= s_.r_inner + h && rho <= s_.r_outer - h) out.push_back(p);
        }
    return out;
  }

  double target_fraction() const {
    double vol = 0.0;
    for (double a : radius_) vol += 4.0 / 3.0 * units::pi * a * a * a;
    return vol / s_.packing_volume();
  }

  void wrap_or_clamp(Vec3& p, std::size_t i) const {
    if (periodic_) {
      for (int k = 0; k < 3; ++k) p[k] -= s_.box[k] * std::floor(p[k] / s_.box[k]);
      return;
    }
    // Keep centres where the overlap force with the walls can act on them.
    const double a = radius_[i];
    p.y() = std::clamp(p.y(), s_.y_bottom_start + 0.5 * a, s_.y_top - 0.5 * a);
    const double rho = std::hypot(p.x(), p.z());
    const double lo = s_.r_inner + 0.5 * a, hi = s_.r_outer - 0.5 * a;
    if (rho < lo || rho > hi) {
      const double target = std::clamp(rho, lo, hi);
      if (rho > 0.0) {
        p.x() *= target / rho;
        p.z() *= target / rho;
      } else {
        p.x() = target;
      }
    }
  }

  // Overlap forces of the inflated spheres; returns the largest overlap where one is > 0, else a
  // value <= 0 (the walls' gaps enter it, the pairs' do not).
  double forces(std::vector<Vec3>& f, double inflate) {
    grid_.clear();
    for (std::size_t i = 0; i < n_; ++i) {
      cell_[i] = grid_.cell_of(pos_[i]);
      grid_.insert(static_cast<std::int32_t>(i), cell_[i]);
    }
    double worst = -std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < n_; ++i) {
      f[i].setZero();
      const double a = inflate * radius_[i];
      if (!periodic_) {
        const Vec3& p = pos_[i];
        const double rho = std::hypot(p.x(), p.z());
        const double ov_b = s_.y_bottom_start + a - p.y(), ov_t = p.y() + a - s_.y_top;
        const double ov_i = s_.r_inner + a - rho, ov_o = rho + a - s_.r_outer;
        worst = std::max({worst, ov_b, ov_t, ov_i, ov_o});
        if (ov_b > 0) f[i].y() += ov_b;
        if (ov_t > 0) f[i].y() -= ov_t;
        if (rho > 0.0) {
          const Vec3 radial(p.x() / rho, 0.0, p.z() / rho);
          if (ov_i > 0) f[i] += ov_i * radial;
          if (ov_o > 0) f[i] -= ov_o * radial;
        }
        if (!obstacles_.empty() && p.y() + a + inflate * obstacle_radius_max_ > s_.y_top) {
          for (const Obstacle& o : obstacles_) {
            const Vec3 d = p - o.centre;
            const double sigma = a + inflate * o.radius;
            const double r2 = d.squaredNorm();
            if (r2 >= sigma * sigma) continue;
            const double r = std::sqrt(r2);
            worst = std::max(worst, sigma - r);
            f[i] += r > 0.0 ? Vec3(d / r * (sigma - r)) : Vec3(0.0, -(sigma - r), 0.0);
          }
        }
      }
    }
    // The neighbour cells from the cell's coordinates (z outermost, x innermost, each axis from
    // c - 1 to c + 1), not from a table of them (~120 B per cell, more than the particles'
    // arrays at N = 10^6).
    int q[3][3], shift[3][3], nq[3];
    for (std::size_t i = 0; i < n_; ++i) {
      const std::array<int, 3> ci = grid_.coords(cell_[i]);
      for (int a = 0; a < 3; ++a) nq[a] = grid_.neighbour_axis(a, ci[a], q[a], shift[a]);
      for (int kz = 0; kz < nq[2]; ++kz)
        for (int ky = 0; ky < nq[1]; ++ky)
          for (int kx = 0; kx < nq[0]; ++kx) {
            const std::array<double, 3> image{static_cast<double>(shift[0][kx]), static_cast<double>(shift[1][ky]),
                                              static_cast<double>(shift[2][kz])};
            accumulate_cell(i, grid_.index(q[0][kx], q[1][ky], q[2][kz]), image, f, inflate, worst);
          }
    }
    return worst;
  }

  // The overlap forces between sphere i and the spheres j > i of one neighbour cell, whose
  // particles are taken at `image` box lengths (-1, 0 or +1 per axis; 0 in a closed cell). On a
  // periodic axis of four or more cells, each wider than d_max, that image is the minimum image
  // for every pair closer than its (inflated) contact distance, so the separation is the
  // minimum image's bit for bit: d - box * image is what d - box * round(d / box) computes there.
  // A pair farther apart may get the other image, and adds nothing either way. On an axis of
  // three cells the other image of a pair two cells apart can be within the inflated contact
  // distance, so there the minimum image is computed.
  void accumulate_cell(std::size_t i, std::int32_t cell, const std::array<double, 3>& image, std::vector<Vec3>& f,
                       double inflate, double& worst) const {
    // forces() inserts the particles in ascending order at the lists' heads, so a list runs
    // down: the first j <= i ends the pairs with j > i.
    for (std::int32_t j = grid_.head(cell); j >= 0; j = grid_.next(j)) {
      if (static_cast<std::size_t>(j) <= i) break;
      Vec3 d = pos_[i] - pos_[j];
      if (periodic_)
        for (int k = 0; k < 3; ++k) d[k] -= s_.box[k] * (grid_.dim(k) >= 4 ? image[k] : std::round(d[k] / s_.box[k]));
      const double sigma = inflate * (radius_[i] + radius_[j]);
      const double r2 = d.squaredNorm();
      // A pair apart: its overlap (<= 0) is never the largest that decides anything (the stop
      // asks whether the largest is below half the margin, > 0), so it is not computed.
      if (r2 >= sigma * sigma) continue;
      const double r = std::sqrt(r2);
      const double ov = sigma - r;
      worst = std::max(worst, ov);
      const Vec3 push = r > 0.0 ? Vec3(d / r * ov) : Vec3(ov, 0.0, 0.0);
      f[i] += push;
      f[j] -= push;
    }
  }

  const Scene& s_;
  std::size_t n_;
  bool periodic_ = false;
  Vec3 lo_, hi_;
  std::vector<double> radius_;
  std::vector<Vec3> pos_;
  std::vector<std::int32_t> cell_;
  CellGrid grid_;
  std::vector<Obstacle> obstacles_;
  double obstacle_radius_max_ = 0.0;
};

}  // namespace

namespace {

std::vector<Particle> make_particles(const std::vector<double>& diameters) {
  std::vector<Particle> out(diameters.size());
  for (std::size_t i = 0; i < out.size(); ++i) out[i] = Particle::sphere(diameters[i]);
  return out;
}

}  // namespace

namespace {
std::string number(double x) {
  std::ostringstream m;
  m.precision(3);
  m << x;
  return m.str();
}
}  // namespace

double packing_reach(const Scene& s, double height) {
  if (s.geometry == Geometry::periodic) return kPackingReachPeriodic;
  const double wall_per_volume = 2.0 / (s.r_outer - s.r_inner) + 2.0 / height;
  return kPackingReachPeriodic - kPackingReachWallSlope * std::min(wall_per_volume, kPackingReachMaxWallPerVolume);
}

void check_packing_reach(const Scene& scene, double v_free, const std::string& source) {
  const bool periodic = scene.geometry == Geometry::periodic;
  const std::string where = periodic ? "in a periodic box" : "in this Couette cell";
  const std::string how = periodic ? " (measured: docs/config.md, Dense packings)"
                                    : " (measured, less near walls: docs/config.md, Dense packings)";
  const double height = periodic ? 0.0 : scene.y_top - scene.y_bottom_start;
  const double fraction = v_free / scene.packing_volume();
  const double reach = packing_reach(scene, height);
  if (!(fraction <= reach))
    throw InputError((source.empty() ? "" : source + ": ") +
                     "infeasible packing: the free particles would fill a volume fraction of " +
                     number(fraction) + " of the " +
                     (periodic ? "box" : scene.y_bottom_start != 0.0 ? "cell above the bottom wall at run.start_time"
                                                                    : "cell") +
                     ", more than the " + number(reach) + " the packing reaches " + where + how + "; lower cell.nu" +
                     (periodic ? " or enlarge cell.box" : " or raise cell.height"));
  check_bottom_room(scene, v_free, source);
}

void check_bottom_room(const Scene& scene, double v_free, const std::string& source) {
  if (scene.bottom_mode != BottomMode::oscillating || !(scene.amplitude > 0.0)) return;
  const std::string how = " (measured, less near walls: docs/config.md, Dense packings)";
  const double room = scene.height - scene.amplitude;
  const double in_room = room > scene.d_max ? v_free / (scene.annulus_area() * room) : INFINITY;
  const double room_reach = room > scene.d_max ? packing_reach(scene, room) : 0.0;
  if (!(in_room <= room_reach))
    throw InputError("bottom.amplitude = " + number(scene.amplitude) +
                     ": at its highest, y = A, the oscillating bottom leaves the particles H - A = " + number(room) +
                     " <d> of the cell height H = " + number(scene.height) + " <d>" +
                     (source.empty() ? std::string() : " (from " + source + ")") + ", " +
                     (room > scene.d_max ? "a volume fraction of " + number(in_room) + ", more than the " +
                                               number(room_reach) + " the packing reaches there" + how
                                         : "no room for a particle of particles.d_max = " + number(scene.d_max) +
                                               " <d>") +
                     ": lower bottom.amplitude or cell.nu (in <d>)");
}

std::vector<Particle> random_packing(const Scene& scene, const std::vector<double>& diameters, Rng& rng) {
  check_packing_reach(scene, solid_volume(diameters));
  Packer packer(scene, diameters);
  const double spacing = packer.place_on_lattice(rng);
  packer.relax(rng, spacing);
  std::vector<Particle> out = make_particles(diameters);
  packer.open_gaps(out);
  return out;
}

std::vector<Particle> initial_particles(const Scene& scene, const std::vector<double>& diameters,
                                        double temperature, Rng& rng,
                                        const std::function<std::vector<Obstacle>(Rng&)>& draw_obstacles) {
  check_packing_reach(scene, solid_volume(diameters));
  Packer packer(scene, diameters);
  const double spacing = packer.place_on_lattice(rng);
  packer.randomise(rng, spacing);
  std::vector<Particle> out = make_particles(diameters);
  draw_velocities(out, temperature, rng);
  if (draw_obstacles) packer.set_obstacles(draw_obstacles(rng));
  packer.minimise();
  packer.open_gaps(out);
  return out;
}

void relax_positions(const Scene& scene, const std::vector<double>& diameters, std::vector<Vec3>& positions,
                     std::vector<Obstacle> obstacles) {
  if (positions.size() != diameters.size()) throw std::logic_error("relax_positions: one position per diameter");
  check_packing_reach(scene, solid_volume(diameters));
  Packer packer(scene, diameters);
  packer.set_positions(std::move(positions));
  packer.set_obstacles(std::move(obstacles));
  packer.minimise();
  // A compression close to jamming is opened like a new packing (init.from to nu = 0.55 from the
  // typical cell: 3.7 neighbours per sphere within 1e-5 <d>, and the run stalled).
  std::vector<Particle> spheres = make_particles(diameters);
  packer.open_gaps(spheres);
  positions = packer.positions();
}

void draw_velocities(std::vector<Particle>& particles, double temperature, Rng& rng) {
  Vec3 momentum = Vec3::Zero();
  double mass = 0.0;
  for (Particle& p : particles) {
    p.v = Vec3(rng.normal(), rng.normal(), rng.normal());
    p.w = Vec3::Zero();
    momentum += p.mass * p.v;
    mass += p.mass;
  }
  const Vec3 mean = momentum / mass;
  double v2 = 0.0;
  for (Particle& p : particles) {
    p.v -= mean;
    v2 += p.v.squaredNorm();
  }
  v2 /= static_cast<double>(particles.size());
  const double scale = v2 > 0.0 && particles.size() > 1 ? std::sqrt(3.0 * temperature / v2) : 0.0;
  for (Particle& p : particles) p.v *= scale;
}

double near_contacts_per_sphere(const Scene& s, std::span<const Particle> ps, double t, double gap) {
  if (ps.empty()) return 0.0;
  const bool periodic = s.geometry == Geometry::periodic;
  // Positions streamed where they are needed, not copied (at N = 10^6 a copy would be 24 MB at
  // the start's memory peak).
  const auto r = [&](std::size_t i) { return ps[i].position_at(t); };
  std::size_t pairs = 0;
  const auto near = [&](std::size_t i, std::size_t j) {
    Vec3 d = r(i) - r(j);
    if (periodic)
      for (int k = 0; k < 3; ++k) d[k] -= s.box[k] * std::round(d[k] / s.box[k]);
    const double reach = ps[i].radius + ps[j].radius + gap;
    if (d.squaredNorm() < reach * reach) ++pairs;
  };
  // Cells at least as wide as the largest reach; a periodic box too small for three of them per
  // side is searched pair by pair.
  const double range = s.d_max + gap;
  const Vec3 lo = periodic ? Vec3::Zero() : Vec3(-s.r_outer, s.y_bottom_start, -s.r_outer);
  const Vec3 hi = periodic ? s.box : Vec3(s.r_outer, s.y_top, s.r_outer);
  if (periodic && (s.box.array() < 3.0 * range).any()) {
    for (std::size_t i = 0; i < ps.size(); ++i)
      for (std::size_t j = i + 1; j < ps.size(); ++j) near(i, j);
  } else {
    CellGrid grid(lo, hi, range, {periodic, periodic, periodic});
    grid.resize_particles(ps.size());
    for (std::size_t i = 0; i < ps.size(); ++i) grid.insert(static_cast<std::int32_t>(i), grid.cell_of(r(i)));
    int q[3][3], shift[3][3], nq[3];
    for (std::size_t i = 0; i < ps.size(); ++i) {
      const std::array<int, 3> ci = grid.coords(grid.cell_of(r(i)));
      for (int a = 0; a < 3; ++a) nq[a] = grid.neighbour_axis(a, ci[a], q[a], shift[a]);
      for (int kz = 0; kz < nq[2]; ++kz)
        for (int ky = 0; ky < nq[1]; ++ky)
          for (int kx = 0; kx < nq[0]; ++kx)
            for (std::int32_t j = grid.head(grid.index(q[0][kx], q[1][ky], q[2][kz])); j >= 0; j = grid.next(j))
              if (static_cast<std::size_t>(j) > i) near(i, static_cast<std::size_t>(j));
    }
  }
  return 2.0 * static_cast<double>(pairs) / static_cast<double>(ps.size());
}

double minimum_gap(const Scene& s, const std::vector<Particle>& ps) {
  double gap = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i < ps.size(); ++i) {
    const Vec3 ri = ps[i].r;
    if (s.geometry == Geometry::couette) {
      const double rho = std::hypot(ri.x(), ri.z());
      gap = std::min({gap, ri.y() - ps[i].radius, s.y_top - ri.y() - ps[i].radius,
                      rho - s.r_inner - ps[i].radius, s.r_outer - rho - ps[i].radius});
    }
    for (std::size_t j = i + 1; j < ps.size(); ++j) {
      Vec3 d = ri - ps[j].r;
      if (s.geometry == Geometry::periodic)
        for (int k = 0; k < 3; ++k) d[k] -= s.box[k] * std::round(d[k] / s.box[k]);
      gap = std::min(gap, d.norm() - ps[i].radius - ps[j].radius);
    }
  }
  return gap;
}

}  // namespace shearcell
