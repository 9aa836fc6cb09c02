// granular-rig-world: the rig's world process. Owns the one World (material, scoop
// contents, scale pan, camera), steps it in real time with the scoop pose and motor duty the
// device processes publish on the physics link, and publishes the scale's raw ADC samples
// (1 kHz) and camera images (on request). The host never talks to this process.
#include <fmt/format.h>
#include <CLI/CLI.hpp>

#include <algorithm>
#include <cmath>

#include "granular/rig/endpoints.hpp"
#include "granular/rig/world_link.hpp"
#include "granular/world/world.hpp"
#include "process_main.hpp"

namespace {

Eigen::Isometry3d to_isometry(const granular::rig::PoseInBase& p) {
  Eigen::Isometry3d t = Eigen::Isometry3d::Identity();
  Eigen::Matrix3d r;
  r << p.rotation[0], p.rotation[1], p.rotation[2], p.rotation[3], p.rotation[4], p.rotation[5],
      p.rotation[6], p.rotation[7], p.rotation[8];
  t.linear() = r;
  t.translation() = Eigen::Vector3d(p.translation_mm[0], p.translation_mm[1], p.translation_mm[2]);
  return t;
}

}  // namespace

int main(int argc, char** argv) {
  using namespace granular;
  return rig::detail::run_process("granular-rig-world", [&] {
    CLI::App app{"granular-rig-world: the HIL rig's world (started by granular rig up)"};
    std::string link_path, ready_path, material;
    std::uint64_t seed = 1;
    double initial_mass_mg = 0.0;
    double step_ms = 4.0;
    app.add_option("--link", link_path, "Physics link file to create")->required();
    app.add_option("--ready-file", ready_path, "Written once the world serves")->required();
    app.add_option("--seed", seed, "World seed");
    app.add_option("--material", material, "Material preset name or file");
    app.add_option("--initial-mass-mg", initial_mass_mg, "Material in the source container");
    app.add_option("--step-ms", step_ms, "World step period")->check(CLI::Range(0.5, 20.0));
    CLI11_PARSE(app, argc, argv);
    rig::detail::install_stop_signals();

    world::WorldConfig config = world::WorldConfig::defaults();
    if (!material.empty()) config.material = world::load_material_preset(material);
    if (initial_mass_mg > 0.0) config.initial_mass_mg = initial_mass_mg;
    world::World w(config, seed);
    auto link = rig::WorldLink::create(link_path);

    // Until the robot publishes a pose, the scoop is parked level 150 mm above the source.
    Eigen::Isometry3d parked = Eigen::Isometry3d::Identity();
    parked.translation() = config.source.floor_centre_in_base_mm + Eigen::Vector3d(0, 0, 150.0);

    SteadyClock clock;
    const Nanoseconds step_period{static_cast<std::int64_t>(step_ms * 1e6)};
    std::uint64_t steps = 0;
    clock.schedule_periodic("world.step", step_period, [&](Nanoseconds now) {
      const Eigen::Isometry3d pose =
          link.scoop_pose_published() ? to_isometry(link.scoop_pose()) : parked;
      double duty = link.vibration_duty();
      if (!std::isfinite(duty)) duty = 0.0;
      w.set_test_weight_mg(link.test_weight_mg());  // checked where it is set
      w.step(now, pose, std::clamp(duty, 0.0, 1.0));
      ++steps;
      if (steps % 25 == 0) {  // every 100 ms: truth for tests and the oracle
        link.publish_truth(
            {w.mass_in_source_mg(), w.mass_in_scoop_mg(), w.mass_in_target_mg(), w.mass_lost_mg()});
      }
    });
    clock.schedule_periodic("world.adc", std::chrono::milliseconds(1), [&](Nanoseconds now) {
      link.publish_adc_sample(now, w.scale_adc_counts(now));
      link.publish_world_time(now);
    });
    clock.schedule_periodic("world.camera", std::chrono::milliseconds(5), [&](Nanoseconds now) {
      if (link.frames_requested() <= link.frames_published()) return;
      const cv::Mat img = w.render_camera_bgr(now);
      cv::Mat bgr = img.isContinuous() ? img : img.clone();
      link.publish_image(bgr.cols, bgr.rows, bgr.ptr<std::uint8_t>(0), now);
    });
    clock.schedule_periodic("world.log", std::chrono::seconds(5), [&](Nanoseconds now) {
      std::fprintf(
          stderr, "world t=%.1f s steps=%llu source=%.1f scoop=%.1f target=%.1f lost=%.1f mg\n",
          std::chrono::duration<double>(now).count(), static_cast<unsigned long long>(steps),
          w.mass_in_source_mg(), w.mass_in_scoop_mg(), w.mass_in_target_mg(), w.mass_lost_mg());
    });
    link.publish_truth(
        {w.mass_in_source_mg(), w.mass_in_scoop_mg(), w.mass_in_target_mg(), w.mass_lost_mg()});
    // The first ADC sample and world time exist before anyone is told the world serves.
    clock.sleep_for(std::chrono::milliseconds(3));
    const auto& cam = config.camera;
    auto num = [](double v) { return fmt::format("{}", v); };
    rig::write_ready_file(
        ready_path,
        {
            {"material", config.material.name},
            {"initial_mass_mg", num(w.initial_mass_mg())},
            {"density_mg_per_mm3", num(config.material.bulk_density_mg_per_mm3)},
            {"source_x_mm", num(config.source.floor_centre_in_base_mm.x())},
            {"source_y_mm", num(config.source.floor_centre_in_base_mm.y())},
            {"source_z_mm", num(config.source.floor_centre_in_base_mm.z())},
            {"source_diameter_mm", num(config.source.inner_diameter_mm)},
            {"source_wall_mm", num(config.source.wall_height_mm)},
            {"target_x_mm", num(config.target.floor_centre_in_base_mm.x())},
            {"target_y_mm", num(config.target.floor_centre_in_base_mm.y())},
            {"target_z_mm", num(config.target.floor_centre_in_base_mm.z())},
            {"target_diameter_mm", num(config.target.inner_diameter_mm)},
            {"target_wall_mm", num(config.target.wall_height_mm)},
            {"camera_width_px", num(cam.width_px)},
            {"camera_height_px", num(cam.height_px)},
            {"camera_centre_u_px", num(cam.centre_u_px)},
            {"camera_centre_v_px", num(cam.centre_v_px)},
            {"scale_offset_counts", num(config.scale.offset_counts)},
            {"scale_gain_counts_per_mg", num(config.scale.gain_counts_per_mg)},
            {"scale_container_mass_mg", num(config.scale.container_mass_mg)},
            {"scale_natural_hz", num(config.scale.natural_frequency_hz)},
            {"scale_damping", num(config.scale.damping_ratio)},
            {"camera_mm_per_px", num(config.source.inner_diameter_mm / 2.0 / cam.inner_radius_px)},
        });
    std::fprintf(stderr, "world serving: material %s, %.1f mg, seed %llu\n",
                 config.material.name.c_str(), w.initial_mass_mg(),
                 static_cast<unsigned long long>(seed));
    rig::detail::serve_until_stopped(clock);
    std::fprintf(stderr, "world stopping\n");
    return 0;
  });
}
