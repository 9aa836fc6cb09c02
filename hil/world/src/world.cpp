#include "granular/world/world.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <stdexcept>
#include <vector>

#include "granular/common/angles.hpp"

namespace granular::world {
namespace {

constexpr double kGravityMmPerS2 = 9810.0;
constexpr double kLiftReleaseMm = 1.0;    // lip this far above the surface: lifted
constexpr double kStopSpeedMmPerS = 2.0;  // blade slower than this ...
constexpr double kStopTimeS = 0.15;       // ... for this long: stopped

std::uint64_t split_seed(std::uint64_t seed, std::uint64_t stream) {
  std::uint64_t z = seed + 0x9e3779b97f4a7c15ull * (stream + 1);
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
  return z ^ (z >> 31);
}

double cross2(const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return a.x() * b.y() - a.y() * b.x();
}

bool in_triangle(const Eigen::Vector2d& p, const Eigen::Vector2d& a, const Eigen::Vector2d& b,
                 const Eigen::Vector2d& c) {
  const double d1 = cross2(b - a, p - a), d2 = cross2(c - b, p - b), d3 = cross2(a - c, p - c);
  const bool neg = d1 < 0 || d2 < 0 || d3<0, pos = d1> 0 || d2 > 0 || d3 > 0;
  return !(neg && pos);
}

/// Parameter of the projection of p on segment ab (clamped) and the distance to it.
std::pair<double, double> project(const Eigen::Vector2d& p, const Eigen::Vector2d& a,
                                  const Eigen::Vector2d& b) {
  const Eigen::Vector2d v = b - a;
  const double len2 = v.squaredNorm();
  const double s = len2 > 0 ? std::clamp((p - a).dot(v) / len2, 0.0, 1.0) : 0.0;
  return {s, (p - (a + s * v)).norm()};
}

double tilt_of(const Eigen::Isometry3d& pose) {
  // Lip-down rotation about the scoop's +y: past 90 deg the floor's normal points down.
  const Eigen::Vector3d ex = pose.linear().col(0), ez = pose.linear().col(2);
  return std::atan2(-ex.z(), ez.z()) * kDegPerRad;
}

}  // namespace

WorldConfig WorldConfig::defaults() {
  WorldConfig c;
  c.material = default_material();
  return c;
}

void WorldConfig::validate() const {
  material.validate();
  auto check_container = [](const ContainerGeometry& g, const char* which) {
    if (!g.floor_centre_in_base_mm.allFinite() || !(g.inner_diameter_mm > 5.0) ||
        !(g.wall_height_mm > 0.0))
      throw std::invalid_argument(std::string("WorldConfig: bad ") + which + " container geometry");
  };
  check_container(source, "source");
  check_container(target, "target");
  for (const ContainerGeometry& g : rack) check_container(g, "rack target");
  if (!(scoop.floor_length_mm > 1.0) || !(scoop.floor_width_mm > 1.0) ||
      !(scoop.capacity_mm3 > 0.0))
    throw std::invalid_argument("WorldConfig: bad scoop geometry");
  if (!(cell_mm >= 0.05 && cell_mm <= 2.0))
    throw std::invalid_argument("WorldConfig: cell_mm must be in [0.05, 2]");
  if (!(initial_mass_mg >= 0.0) || !std::isfinite(initial_mass_mg))
    throw std::invalid_argument("WorldConfig: initial_mass_mg must be >= 0");
  if (!(motion_coupling_mg_per_m_s2 >= 0.0) || !(contact_stiffness_mg_per_mm >= 0.0) ||
      !(contact_load_max_mg >= 0.0))
    throw std::invalid_argument("WorldConfig: coupling and contact parameters must be >= 0");
  scale.validate();
  camera.validate();
}

World::World(const WorldConfig& config, std::uint64_t seed)
    : config_((config.validate(), config)),
      seed_(seed),
      field_(config.source.inner_diameter_mm / 2.0, config.cell_mm,
             config.material.bulk_density_mg_per_mm3, config.material.repose_angle_deg),
      contents_(config.material,
                config.scoop.capacity_mm3 * config.material.bulk_density_mg_per_mm3),
      scale_(config.scale, split_seed(seed, 1), config.scale.container_mass_mg),
      rng_(split_seed(seed, 2)),
      coupling_rng_(split_seed(seed, 3)),
      layout_(config.initial_layout) {
  if (config_.initial_mass_mg > 0.0)
    layout_ = generate_initial_state(field_, config_.initial_layout, config_.initial_mass_mg,
                                     split_seed(seed, 4));
  initial_q_ = field_.total_quanta();
  scale_ = ScaleModel(config_.scale, split_seed(seed, 1),
                      config_.scale.container_mass_mg + field_.total_mass_mg());
}

World::Lip World::lip_in_source(const Eigen::Isometry3d& pose) const {
  const double x = config_.scoop.floor_length_mm / 2.0, w = config_.scoop.floor_width_mm / 2.0;
  const Eigen::Vector3d o = config_.source.floor_centre_in_base_mm;
  return {pose * Eigen::Vector3d(x, -w, 0.0) - o, pose * Eigen::Vector3d(x, w, 0.0) - o};
}

int World::nearest_inside_cell(double x_mm, double y_mm) const {
  if (auto c = field_.cell_at(x_mm, y_mm)) return *c;
  const double r = std::hypot(x_mm, y_mm);
  const double limit = field_.radius_mm() - field_.cell_mm();
  if (r > limit && r > 0.0) {
    x_mm *= limit / r;
    y_mm *= limit / r;
  }
  if (auto c = field_.cell_at(x_mm, y_mm)) return *c;
  return *field_.cell_at(0.0, 0.0);
}

void World::step(Nanoseconds now, const Eigen::Isometry3d& pose, double drive) {
  if (!(drive >= 0.0 && drive <= 1.0))
    throw std::invalid_argument("World::step: vibration duty must be in [0, 1]");
  if (!pose.matrix().allFinite()) throw std::invalid_argument("World::step: pose is not finite");
  if (have_pose_ && now < last_t_) throw std::invalid_argument("World::step: time went backwards");
  const Lip lip = lip_in_source(pose);
  const double tilt = tilt_of(pose);
  if (!have_pose_ || now == last_t_) {
    have_pose_ = true;
    last_t_ = now;
    last_pose_ = pose;
    last_lip_ = lip;
    last_tilt_deg_ = tilt;
    return;
  }
  const double dt = std::chrono::duration<double>(now - last_t_).count();
  scale_.advance_to(now);

  // Kinematics by finite differences (the world sees only poses).
  const double rate = (tilt - last_tilt_deg_) / dt;
  const double angular_accel = (rate - tilt_rate_deg_s_) / dt;
  const Eigen::Vector3d velocity = (pose.translation() - last_pose_.translation()) / dt;
  const double accel_m_s2 = ((velocity - last_velocity_mm_s_) / dt).norm() / 1000.0;

  // The blade against the material.
  const double z_low = std::min(lip.a.z(), lip.b.z());
  const double reach = field_.radius_mm() + config_.scoop.floor_width_mm;
  const Eigen::Vector3d mid = 0.5 * (lip.a + lip.b);
  if (z_low - config_.material.grain_diameter_mm < field_.max_height_bound_mm() + 0.05 &&
      std::hypot(mid.x(), mid.y()) < reach)
    sweep(lip, dt, tilt);
  release_fronts(lip, dt);

  // The scoop's contents.
  const MassQuanta out = contents_.step(dt, tilt, angular_accel, drive, rng_);
  if (out > 0) land(out, pose * Eigen::Vector3d(config_.scoop.floor_length_mm / 2.0, 0.0, 0.0));

  if (field_.needs_relaxation()) field_.relax();

  // The pan's load from now on.
  double load =
      config_.scale.container_mass_mg + test_weight_mg_ + to_mg(field_.total_quanta() + plow_q_);
  if (z_low < 0.0 && std::hypot(mid.x(), mid.y()) < field_.radius_mm())
    load += std::min(config_.contact_load_max_mg, -z_low * config_.contact_stiffness_mg_per_mm);
  const Eigen::Vector3d rel = pose.translation() - config_.source.floor_centre_in_base_mm;
  const double proximity = std::exp(-rel.head<2>().norm() / 100.0);
  load = std::max(load, 0.0);  // a hand can lift the pan's load, not pull the pan up
  if (config_.motion_coupling_mg_per_m_s2 > 0.0 && accel_m_s2 > 0.0)
    load += config_.motion_coupling_mg_per_m_s2 * accel_m_s2 * proximity *
            std::normal_distribution<double>(0.0, 1.0)(coupling_rng_);
  scale_.set_load_mg(load);

  last_t_ = now;
  last_pose_ = pose;
  last_lip_ = lip;
  last_tilt_deg_ = tilt;
  tilt_rate_deg_s_ = rate;
  last_velocity_mm_s_ = velocity;
}

void World::sweep(const Lip& lip, double dt_s, double pitch_deg) {
  const Eigen::Vector2d a = lip.a.head<2>(), b = lip.b.head<2>();
  const Eigen::Vector2d pa = last_lip_.a.head<2>(), pb = last_lip_.b.head<2>();
  const double cell = field_.cell_mm();
  const double film = config_.material.floor_film_mm, grain = config_.material.grain_diameter_mm;
  const double min_x = std::min({a.x(), b.x(), pa.x(), pb.x()}) - cell,
               max_x = std::max({a.x(), b.x(), pa.x(), pb.x()}) + cell;
  const double min_y = std::min({a.y(), b.y(), pa.y(), pb.y()}) - cell,
               max_y = std::max({a.y(), b.y(), pa.y(), pb.y()}) + cell;
  const int n = field_.cells_per_side();
  const int x0 = std::max(0, field_.column_of(min_x)),
            x1 = std::min(n - 1, field_.column_of(max_x));
  const int y0 = std::max(0, field_.row_of(min_y)), y1 = std::min(n - 1, field_.row_of(max_y));
  MassQuanta swept = 0;
  for (int iy = y0; iy <= y1; ++iy)
    for (int ix = x0; ix <= x1; ++ix) {
      if (!field_.inside(ix, iy)) continue;
      const int idx = field_.index(ix, iy);
      if (field_.quanta(idx) == 0) continue;
      const Eigen::Vector2d p(field_.cell_x_mm(ix), field_.cell_y_mm(iy));
      const auto [s, dist] = project(p, a, b);
      const bool covered =
          dist <= 0.5 * cell || in_triangle(p, pa, pb, b) || in_triangle(p, pa, b, a);
      if (!covered) continue;
      const double cut = std::max(film, lip.a.z() + s * (lip.b.z() - lip.a.z()) - grain);
      const MassQuanta keep = field_.quanta_for_height(cut);
      if (field_.quanta(idx) > keep) {
        const MassQuanta r = field_.remove(idx, field_.quanta(idx) - keep);
        swept += r;
      }
    }
  if (swept == 0) return;

  // Some spills past the two ends of the blade.
  const Eigen::Vector2d across =
      (b - a).norm() > 1e-9 ? Eigen::Vector2d((b - a).normalized()) : Eigen::Vector2d(0, 1);
  const MassQuanta spill =
      static_cast<MassQuanta>(static_cast<double>(swept) * config_.material.side_spill_fraction) /
      2;
  for (const Eigen::Vector2d& end :
       {Eigen::Vector2d(a - across * cell), Eigen::Vector2d(b + across * cell)}) {
    if (spill <= 0) break;
    if (auto c = field_.cell_at(end.x(), end.y())) {
      field_.add(*c, spill);
      swept -= spill;
    }
  }

  // Lip first (moving along the scoop's +x) at a moderate pitch: onto the blade; otherwise
  // (heel first, sideways, steep like a plough): pushed ahead.
  const Eigen::Vector2d move = 0.5 * (a + b) - 0.5 * (pa + pb);
  const double speed = move.norm() / dt_s;
  const Eigen::Vector2d ex_h(across.y(), -across.x());  // scoop +x, horizontal
  double cosine = 0.5;
  if (move.norm() > 1e-9) {
    cosine = move.normalized().dot(ex_h);
    last_dir_ = move.normalized();
  }
  const double entry =
      std::clamp((80.0 - pitch_deg) / 20.0, 0.0, 1.0) * (pitch_deg > -5.0 ? 1.0 : 0.0);
  const double share = std::clamp((cosine - 0.2) / 0.6, 0.0, 1.0) * entry;
  const auto onto_blade = static_cast<MassQuanta>(static_cast<double>(swept) * share);
  blade_q_ += onto_blade;
  plow_q_ += swept - onto_blade;
  if (onto_blade > 0) {
    const double w = to_mg(onto_blade);
    blade_pitch_sum_ += w * pitch_deg;
    blade_speed_sum_ += w * speed;
    blade_weight_ += w;
    blade_area_mm2_ += share * move.norm() * (b - a).norm();  // the area it came from
  }
}

void World::release_fronts(const Lip& lip, double dt_s) {
  if (blade_q_ == 0 && plow_q_ == 0) return;
  const Eigen::Vector3d mid = 0.5 * (lip.a + lip.b);
  const Eigen::Vector3d last_mid = 0.5 * (last_lip_.a + last_lip_.b);
  const double speed = (mid - last_mid).head<2>().norm() / dt_s;
  stopped_s_ = speed < kStopSpeedMmPerS ? stopped_s_ + dt_s : 0.0;
  const double surface =
      std::max(field_.height_at_mm(mid.x(), mid.y()), config_.material.floor_film_mm);
  const bool lifted = std::min(lip.a.z(), lip.b.z()) > surface + kLiftReleaseMm;
  if (plow_q_ > 0 && (lifted || stopped_s_ >= kStopTimeS)) {
    deposit_ahead(plow_q_, lip, last_dir_, 0.0, 2.5);
    plow_q_ = 0;
  }
  if (blade_q_ > 0 && lifted) {
    const MaterialPreset& m = config_.material;
    const double pitch = blade_pitch_sum_ / blade_weight_;
    const double speed_mean = blade_speed_sum_ / blade_weight_;
    // How thick the layer was that the blade cut (its on-blade volume over the area swept
    // onto it, at least a cell's strip): thin layers slide off.
    const double area_mm2 =
        std::max(blade_area_mm2_, field_.cell_mm() * config_.scoop.floor_width_mm);
    const double thickness_mm = blade_weight_ / m.bulk_density_mg_per_mm3 / area_mm2;
    const double pitch_term = std::max(
        0.0, 1.0 - std::pow((pitch - m.capture_optimal_pitch_deg) / m.capture_pitch_width_deg, 2));
    const double speed_term = 1.0 / (1.0 + std::pow(speed_mean / m.capture_speed_ref_mm_per_s, 2));
    const double t3 = thickness_mm * thickness_mm * thickness_mm;
    const double thin_term =
        t3 / (t3 + m.capture_thin_layer_mm * m.capture_thin_layer_mm * m.capture_thin_layer_mm);
    const double fraction = std::clamp(m.capture_max_fraction * pitch_term * speed_term *
                                           thin_term * lognormal_factor(m.capture_noise_cv, rng_),
                                       0.0, 1.0);
    const MassQuanta kept =
        contents_.add(static_cast<MassQuanta>(static_cast<double>(blade_q_) * fraction));
    // What slid off falls back just in front of and under the lip.
    deposit_ahead(blade_q_ - kept, lip, last_dir_, -1.5, 1.5);
    blade_q_ = 0;
    blade_pitch_sum_ = blade_speed_sum_ = blade_weight_ = blade_area_mm2_ = 0.0;
  }
}

void World::deposit_ahead(MassQuanta q, const Lip& lip, const Eigen::Vector2d& dir, double from_mm,
                          double to_mm) {
  if (q <= 0) return;
  const Eigen::Vector2d a = lip.a.head<2>(), b = lip.b.head<2>();
  std::vector<int> cells;
  for (int attempt = 0; attempt < 2 && cells.empty(); ++attempt) {
    const double lo = attempt == 0 ? from_mm : -3.0, hi = attempt == 0 ? to_mm : 3.0;
    const double reach = std::max(std::abs(lo), std::abs(hi)) + field_.cell_mm();
    const double min_x = std::min(a.x(), b.x()) - reach, max_x = std::max(a.x(), b.x()) + reach;
    const double min_y = std::min(a.y(), b.y()) - reach, max_y = std::max(a.y(), b.y()) + reach;
    const int n = field_.cells_per_side();
    for (int iy = std::max(0, field_.row_of(min_y)); iy <= std::min(n - 1, field_.row_of(max_y));
         ++iy)
      for (int ix = std::max(0, field_.column_of(min_x));
           ix <= std::min(n - 1, field_.column_of(max_x)); ++ix) {
        if (!field_.inside(ix, iy)) continue;
        const Eigen::Vector2d p(field_.cell_x_mm(ix), field_.cell_y_mm(iy));
        const Eigen::Vector2d v = b - a;
        const double s = v.squaredNorm() > 0 ? (p - a).dot(v) / v.squaredNorm() : 0.0;
        if (s < 0.0 || s > 1.0) continue;
        const double along = (p - a).dot(dir);
        if (along >= lo && along <= hi) cells.push_back(field_.index(ix, iy));
      }
  }
  if (cells.empty()) {
    const Eigen::Vector2d m = 0.5 * (a + b);
    cells.push_back(nearest_inside_cell(m.x(), m.y()));
  }
  const auto count = static_cast<MassQuanta>(cells.size());
  const MassQuanta each = q / count;
  for (int c : cells) field_.add(c, each);
  field_.add(cells.front(), q - each * count);
}

void World::land(MassQuanta q, const Eigen::Vector3d& lip_base) {
  const Eigen::Vector3d s = lip_base - config_.source.floor_centre_in_base_mm;
  const Eigen::Vector3d t = lip_base - config_.target.floor_centre_in_base_mm;
  if (std::hypot(s.x(), s.y()) < config_.source.inner_diameter_mm / 2.0 && s.z() > -1.0) {
    const int c = nearest_inside_cell(s.x(), s.y());
    const double fall_mm = std::max(0.0, s.z() - field_.height_mm(c));
    field_.add(c, q);
    // A grain falling h hits with momentum m sqrt(2 g h): its impulse in mg*s is that / g.
    scale_.add_impulse_mg_s(to_mg(q) * std::sqrt(2.0 * kGravityMmPerS2 * fall_mm) /
                            kGravityMmPerS2);
  } else if (std::hypot(t.x(), t.y()) < config_.target.inner_diameter_mm / 2.0 && t.z() > -1.0) {
    target_q_ += q;
  } else {
    for (std::size_t i = 0; i < config_.rack.size(); ++i) {
      const ContainerGeometry& g = config_.rack[i];
      const Eigen::Vector3d r = lip_base - g.floor_centre_in_base_mm;
      if (std::hypot(r.x(), r.y()) < g.inner_diameter_mm / 2.0 && r.z() > -1.0) {
        if (rack_q_.size() < config_.rack.size()) rack_q_.resize(config_.rack.size(), 0);
        rack_q_[i] += q;
        return;
      }
    }
    lost_q_ += q;
  }
}

void World::set_test_weight_mg(double mass_mg) {
  if (!std::isfinite(mass_mg)) throw std::invalid_argument("World: a test weight must be finite");
  test_weight_mg_ = mass_mg;
}

std::int32_t World::scale_adc_counts(Nanoseconds now) {
  return scale_.sample_counts(now);
}

cv::Mat World::render_camera_bgr(Nanoseconds now) const {
  if (!camera_)
    camera_ = std::make_unique<CameraRenderer>(field_, config_.material, config_.camera);
  return camera_->render(field_, split_seed(seed_, 5) ^ static_cast<std::uint64_t>(now.count()));
}

double World::mass_in_source_mg() const {
  return to_mg(field_.total_quanta() + plow_q_);
}
double World::mass_in_scoop_mg() const {
  return to_mg(contents_.mass_quanta() + blade_q_);
}
double World::mass_in_target_mg() const {
  MassQuanta q = target_q_;
  for (const MassQuanta r : rack_q_) q += r;
  return to_mg(q);
}

double World::mass_in_target_at_mg(int i) const {
  if (i == 0) return to_mg(target_q_);
  if (i < 0 || static_cast<std::size_t>(i) > config_.rack.size())
    throw std::out_of_range("no target position " + std::to_string(i));
  const auto k = static_cast<std::size_t>(i - 1);
  return to_mg(k < rack_q_.size() ? rack_q_[k] : 0);
}
double World::mass_lost_mg() const {
  return to_mg(lost_q_);
}
double World::initial_mass_mg() const {
  return to_mg(initial_q_);
}
MassQuanta World::total_quanta() const {
  return field_.total_quanta() + plow_q_ + contents_.mass_quanta() + blade_q_ + target_q_ +
         lost_q_ + std::accumulate(rack_q_.begin(), rack_q_.end(), MassQuanta{0});
}

}  // namespace granular::world
