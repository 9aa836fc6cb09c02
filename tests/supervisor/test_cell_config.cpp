#include <gtest/gtest.h>

#include <fstream>
#include <regex>

#include "granular/common/data_directory.hpp"
#include "granular/common/errors.hpp"
#include "granular/supervisor/cell_config.hpp"

namespace gsv = granular::supervisor;

namespace {

std::string error_of(const std::string& text) {
  try {
    (void)gsv::parse_cell_yaml(text, "c.yaml");
  } catch (const granular::UsageError& e) {
    return e.what();
  }
  return "";
}

std::string builtin_text() {
  return gsv::to_yaml(gsv::builtin_simulated_cell());
}

}  // namespace

TEST(CellConfig, BuiltinCellHasTheConventionsDefaults) {
  const auto c = gsv::builtin_simulated_cell();
  EXPECT_TRUE(c.simulated());
  EXPECT_DOUBLE_EQ(c.source.inner_diameter_mm, 65.0);
  EXPECT_DOUBLE_EQ(c.source.floor_centre_in_base_mm[0], 400.0);
  EXPECT_DOUBLE_EQ(c.target.floor_centre_in_base_mm[1], 220.0);
  EXPECT_DOUBLE_EQ(c.scooper.tcp_offset_mm, 140.0);
  EXPECT_DOUBLE_EQ(c.camera.mm_per_px, 0.1625);
  EXPECT_DOUBLE_EQ(c.limits.min_target_mg, 5.0);
  EXPECT_DOUBLE_EQ(c.limits.max_target_mg, 200.0);
  EXPECT_DOUBLE_EQ(c.limits.edge_case_below_mg, 3000.0);
  EXPECT_DOUBLE_EQ(c.tolerance_mg, 1.0);
}

TEST(CellConfig, RoundTripsThroughYaml) {
  gsv::CellConfig c = gsv::builtin_simulated_cell();
  c.name = "lab-2";
  c.kind = "hardware";
  c.can = {"socketcan:can0", 12};
  c.robot = {"192.168.125.1", 6511};
  c.camera.device = "/dev/video2";
  c.tolerance_mg = 0.5;
  const auto back = gsv::parse_cell_yaml(gsv::to_yaml(c), "x");
  EXPECT_EQ(back.name, "lab-2");
  EXPECT_FALSE(back.simulated());
  EXPECT_EQ(back.can.interface, "socketcan:can0");
  EXPECT_EQ(back.can.node_id, 12);
  EXPECT_EQ(back.robot.address, "192.168.125.1");
  EXPECT_EQ(back.robot.egm_port, 6511);
  EXPECT_EQ(back.camera.device, "/dev/video2");
  EXPECT_DOUBLE_EQ(back.tolerance_mg, 0.5);
  EXPECT_DOUBLE_EQ(back.target.inner_diameter_mm, 50.0);
}

TEST(CellConfig, MissingKeysAreNamed) {
  const std::string full = builtin_text();
  EXPECT_EQ(error_of(std::regex_replace(full, std::regex("  reserve_mg: .*\n"), "")),
            "cell file c.yaml: missing key limits.reserve_mg");
  EXPECT_EQ(error_of(std::regex_replace(full, std::regex("tolerance_mg: .*\n"), "")),
            "cell file c.yaml: missing key tolerance_mg");
  EXPECT_EQ(error_of(std::regex_replace(full, std::regex("  node_id: .*\n"), "")),
            "cell file c.yaml: missing key can.node_id");
}

TEST(CellConfig, UnknownKeysAreNamed) {
  EXPECT_EQ(error_of(builtin_text() + "colour: red\n"), "cell file c.yaml: unknown key colour");
  const std::string with_fps =
      std::regex_replace(builtin_text(), std::regex("camera:\n"), "camera:\n  fps: 30\n");
  EXPECT_EQ(error_of(with_fps), "cell file c.yaml: unknown key camera.fps");
}

TEST(CellConfig, BadValuesAreNamed) {
  const std::string full = builtin_text();
  EXPECT_EQ(error_of(std::regex_replace(full, std::regex("  inner_diameter_mm: 65\n"),
                                        "  inner_diameter_mm: -65\n")),
            "cell file c.yaml: source.inner_diameter_mm must be > 0");
  EXPECT_EQ(error_of(std::regex_replace(full, std::regex("  node_id: 1\n"), "  node_id: 300\n")),
            "cell file c.yaml: can.node_id must be in 0..15");
  EXPECT_EQ(error_of(std::regex_replace(full, std::regex("kind: simulated"), "kind: dream")),
            "cell file c.yaml: kind must be simulated or hardware, not dream");
  EXPECT_EQ(error_of(std::regex_replace(full, std::regex("  egm_port: 6510"), "  egm_port: many")),
            "cell file c.yaml: robot.egm_port must be an integer");
  EXPECT_EQ(
      error_of(std::regex_replace(full, std::regex("tolerance_mg: 1\n"), "tolerance_mg: 0.1\n")),
      "cell file c.yaml: tolerance_mg must be in 0.2..5 mg");
  EXPECT_EQ(
      error_of(std::regex_replace(full, std::regex("tolerance_mg: 1\n"), "tolerance_mg: 6\n")),
      "cell file c.yaml: tolerance_mg must be in 0.2..5 mg");
  EXPECT_NE(error_of("source: [1, 2\n").find("not valid YAML"), std::string::npos);
  EXPECT_EQ(error_of("- a\n- b\n"), "cell file c.yaml: the file must be a YAML map");
  EXPECT_THROW(gsv::load_cell_file("/nonexistent/cell.yaml"), granular::UsageError);
}

TEST(CellConfig, FeedbackTimeoutIsOptionalWithADefaultAndRangeChecked) {
  const std::string with = builtin_text();
  ASSERT_NE(with.find("feedback_timeout_ms: 200"), std::string::npos) << with;
  EXPECT_EQ(gsv::parse_cell_yaml(with, "x").robot.feedback_timeout_ms, 200);
  std::string without = with;
  without.erase(without.find("  feedback_timeout_ms: 200\n"),
                std::string("  feedback_timeout_ms: 200\n").size());
  EXPECT_EQ(gsv::parse_cell_yaml(without, "x").robot.feedback_timeout_ms, 200)
      << "absent: the default";
  std::string longer = with;
  longer.replace(longer.find("feedback_timeout_ms: 200"), 24, "feedback_timeout_ms: 750");
  EXPECT_EQ(gsv::parse_cell_yaml(longer, "x").robot.feedback_timeout_ms, 750);
  std::string bad = with;
  bad.replace(bad.find("feedback_timeout_ms: 200"), 24, "feedback_timeout_ms: 5");
  EXPECT_NE(error_of(bad).find("robot.feedback_timeout_ms must be in 20..10000"), std::string::npos)
      << error_of(bad);
}

TEST(CellConfig, ControllerKeysAreOptionalWithTheShippedModulesDefaults) {
  // Without the keys: the values of host/hardware/controller's RAPID module.
  std::string text = builtin_text();
  for (const char* key : {"egm_device", "comm_timeout_s", "convergence_band_deg"}) {
    ASSERT_NE(text.find(std::string("  ") + key + ": "), std::string::npos) << key << "\n" << text;
    text = std::regex_replace(text, std::regex(std::string("  ") + key + ": .*\n"), "");
  }
  const auto c = gsv::parse_cell_yaml(text, "x");
  EXPECT_EQ(c.robot.egm_device, "EGM_CELL");
  EXPECT_DOUBLE_EQ(c.robot.comm_timeout_s, 1.0);
  for (const double band : c.robot.convergence_band_deg) EXPECT_DOUBLE_EQ(band, 0.1);

  // Set, they are read and written back.
  gsv::CellConfig other = gsv::builtin_simulated_cell();
  other.robot.egm_device = "UCdevice";
  other.robot.comm_timeout_s = 2.5;
  other.robot.convergence_band_deg = {0.1, 0.1, 0.2, 0.3, 0.3, 0.5};
  const auto back = gsv::parse_cell_yaml(gsv::to_yaml(other), "x");
  EXPECT_EQ(back.robot.egm_device, "UCdevice");
  EXPECT_DOUBLE_EQ(back.robot.comm_timeout_s, 2.5);
  EXPECT_EQ(back.robot.convergence_band_deg, other.robot.convergence_band_deg);
}

TEST(CellConfig, ControllerKeysAreChecked) {
  const std::string full = builtin_text();
  auto with = [&](const std::string& key, const std::string& value) {
    return std::regex_replace(full, std::regex("  " + key + ": .*\n"),
                              "  " + key + ": " + value + "\n");
  };
  EXPECT_EQ(error_of(with("egm_device", "\"EGM CELL\"")),
            "cell file c.yaml: robot.egm_device must be 1..32 letters, digits or _, starting with "
            "a letter, not EGM CELL");
  EXPECT_NE(error_of(with("egm_device", "\"1st\"")).find("robot.egm_device must be"),
            std::string::npos);
  EXPECT_EQ(error_of(with("comm_timeout_s", "0")),
            "cell file c.yaml: robot.comm_timeout_s must be in 0.1..60");
  EXPECT_EQ(error_of(with("comm_timeout_s", "soon")),
            "cell file c.yaml: robot.comm_timeout_s must be a number");
  EXPECT_EQ(error_of(with("convergence_band_deg", "[0.1, 0.1, 0.1]")),
            "cell file c.yaml: robot.convergence_band_deg must be a list of 6 numbers");
  EXPECT_EQ(error_of(with("convergence_band_deg", "[0.1, 0.1, 0.1, 0.1, 0.1, -0.1]")),
            "cell file c.yaml: robot.convergence_band_deg must be 6 numbers in (0, 5]");
}

TEST(CellConfig, ScaleIsOptionalTheBoardByDefaultOrAnMtSicsBalance) {
  const std::string full = builtin_text();
  ASSERT_NE(full.find("scale:\n  kind: board\n"), std::string::npos) << full;
  EXPECT_EQ(gsv::parse_cell_yaml(full, "x").scale.kind, "board");
  const std::string without = std::regex_replace(full, std::regex("scale:\n  kind: board\n"), "");
  EXPECT_EQ(gsv::parse_cell_yaml(without, "x").scale.kind, "board") << "absent: the board";

  const std::string hardware =
      std::regex_replace(without, std::regex("kind: simulated"), "kind: hardware");
  auto with_scale = [&](const std::string& scale) { return hardware + "scale: " + scale + "\n"; };
  const auto serial =
      gsv::parse_cell_yaml(with_scale("{kind: mt-sics, device: /dev/ttyUSB0, baud: 19200}"), "x");
  EXPECT_TRUE(serial.scale.mt_sics());
  EXPECT_EQ(serial.scale.device, "/dev/ttyUSB0");
  EXPECT_EQ(serial.scale.baud, 19200);
  EXPECT_EQ(gsv::parse_cell_yaml(with_scale("{kind: mt-sics, device: /dev/ttyS0}"), "x").scale.baud,
            9600);
  const auto tcp = gsv::parse_cell_yaml(with_scale("{kind: mt-sics, tcp: 10.0.0.5:4001}"), "x");
  EXPECT_EQ(tcp.scale.tcp, "10.0.0.5:4001");
  // Written back and read again.
  EXPECT_EQ(gsv::parse_cell_yaml(gsv::to_yaml(tcp), "x").scale.tcp, "10.0.0.5:4001");
  const auto serial_back = gsv::parse_cell_yaml(gsv::to_yaml(serial), "x");
  EXPECT_EQ(serial_back.scale.device, "/dev/ttyUSB0");
  EXPECT_EQ(serial_back.scale.baud, 19200);

  // How a settled mass is found: the stream estimate by default, the stable flag on request.
  EXPECT_EQ(tcp.scale.settle, "estimate");
  EXPECT_DOUBLE_EQ(tcp.scale.update_rate_hz, 20.0);
  const auto flag = gsv::parse_cell_yaml(
      with_scale("{kind: mt-sics, tcp: h:1, settle: stable-flag, update_rate_hz: 10, "
                 "pan_natural_hz: 1.5, pan_damping: 0.6}"),
      "x");
  EXPECT_EQ(flag.scale.settle, "stable-flag");
  const auto flag_back = gsv::parse_cell_yaml(gsv::to_yaml(flag), "x");
  EXPECT_EQ(flag_back.scale.settle, "stable-flag");
  EXPECT_DOUBLE_EQ(flag_back.scale.update_rate_hz, 10.0);
  EXPECT_DOUBLE_EQ(flag_back.scale.pan_natural_hz, 1.5);
  EXPECT_DOUBLE_EQ(flag_back.scale.pan_damping, 0.6);
}

TEST(CellConfig, ScaleKeysAreChecked) {
  const std::string hardware = std::regex_replace(
      std::regex_replace(builtin_text(), std::regex("scale:\n  kind: board\n"), ""),
      std::regex("kind: simulated"), "kind: hardware");
  auto err = [&](const std::string& scale) {
    return error_of(hardware + "scale: " + scale + "\n");
  };
  EXPECT_EQ(err("{kind: mt-sics, tcp: h:1, colour: red}"),
            "cell file c.yaml: unknown key scale.colour");
  EXPECT_EQ(err("{kind: board, device: /dev/ttyUSB0}"),
            "cell file c.yaml: unknown key scale.device");
  EXPECT_EQ(err("{kind: mt-sics, tcp: h:1, baud: 9600}"),
            "cell file c.yaml: unknown key scale.baud");
  EXPECT_EQ(err("{kind: scales}"),
            "cell file c.yaml: scale.kind must be board or mt-sics, not scales");
  EXPECT_EQ(
      err("{kind: mt-sics}"),
      "cell file c.yaml: scale of kind mt-sics needs exactly one of scale.device or scale.tcp");
  EXPECT_EQ(
      err("{kind: mt-sics, device: /dev/ttyUSB0, tcp: h:1}"),
      "cell file c.yaml: scale of kind mt-sics needs exactly one of scale.device or scale.tcp");
  EXPECT_NE(
      err("{kind: mt-sics, device: /dev/ttyUSB0, baud: 9601}").find("scale.baud must be one of"),
      std::string::npos);
  EXPECT_EQ(err("{kind: mt-sics, tcp: nohost}"),
            "cell file c.yaml: scale.tcp must be HOST:PORT with a port 1..65535, not nohost");
  EXPECT_EQ(err("{kind: mt-sics, tcp: h:99999}"),
            "cell file c.yaml: scale.tcp must be HOST:PORT with a port 1..65535, not h:99999");
  EXPECT_EQ(err("{kind: mt-sics, tcp: h:1, settle: soon}"),
            "cell file c.yaml: scale.settle must be estimate or stable-flag, not soon");
  EXPECT_EQ(err("{kind: mt-sics, tcp: h:1, pan_damping: 1.2}"),
            "cell file c.yaml: scale.pan_damping must be in 0.02..0.95, not 1.2");
  EXPECT_EQ(err("{kind: mt-sics, tcp: h:1, update_rate_hz: 0}"),
            "cell file c.yaml: scale.update_rate_hz must be in 1..1000, not 0");
  EXPECT_EQ(err("{kind: board, settle: estimate}"), "cell file c.yaml: unknown key scale.settle");
  EXPECT_EQ(err("{kind}"), "cell file c.yaml: missing key scale.kind");
  const std::string simulated = std::regex_replace(
      builtin_text(), std::regex("scale:\n  kind: board\n"), "scale: {kind: mt-sics, tcp: h:1}\n");
  EXPECT_EQ(error_of(simulated),
            "cell file c.yaml: scale.kind mt-sics needs a cell of kind hardware");
}

// Each section's keys are a list (the schema): a key the section does not list is named as
// unknown before anything else of that section is read, so a misspelt required key says so
// rather than "missing".
TEST(CellConfig, AMisspeltKeyIsNamedAsUnknown) {
  const std::string full = builtin_text();
  EXPECT_EQ(error_of(std::regex_replace(full, std::regex("  address: "), "  adress: ")),
            "cell file c.yaml: unknown key robot.adress");
  EXPECT_EQ(error_of(std::regex_replace(full, std::regex("  tcp_offset_mm: "), "  tcp_offset: ")),
            "cell file c.yaml: unknown key scooper.tcp_offset");
  EXPECT_EQ(error_of(std::regex_replace(full, std::regex("\nlimits:\n"), "\nlimit:\n")),
            "cell file c.yaml: unknown key limit");
}

TEST(CellConfig, TheRobotsAddressAndReferenceBound) {
  const std::string full = builtin_text();
  auto with_robot = [&](const std::string& from, const std::string& to) {
    return std::regex_replace(full, std::regex(from), to);
  };
  EXPECT_EQ(error_of(with_robot("  address: \"127.0.0.1\"", "  address: \"robot.local\"")),
            "cell file c.yaml: robot.address must be the controller's IPv4 address such as "
            "192.168.125.1, not robot.local");
  EXPECT_DOUBLE_EQ(gsv::builtin_simulated_cell().robot.max_reference_deviation_deg, 10.0);
  const auto wide = gsv::parse_cell_yaml(
      with_robot("  max_reference_deviation_deg: 10\n", "  max_reference_deviation_deg: 27.5\n"),
      "x");
  EXPECT_DOUBLE_EQ(wide.robot.max_reference_deviation_deg, 27.5);
  EXPECT_DOUBLE_EQ(gsv::parse_cell_yaml(gsv::to_yaml(wide), "x").robot.max_reference_deviation_deg,
                   27.5);
  EXPECT_EQ(error_of(with_robot("  max_reference_deviation_deg: 10\n",
                                "  max_reference_deviation_deg: 90\n")),
            "cell file c.yaml: robot.max_reference_deviation_deg must be in 0.5..45");
  EXPECT_DOUBLE_EQ(gsv::parse_cell_yaml(with_robot("  max_reference_deviation_deg: 10\n", ""), "x")
                       .robot.max_reference_deviation_deg,
                   10.0)
      << "optional, default 10";
}

// The shipped cell files parse, and the real cell's example explains every value it sets
// (a comment on the key's line: the unit, the range, how to measure it).
TEST(CellConfig, TheShippedExamplesParseAndTheRealCellsExplainsEveryKey) {
  const auto dir = granular::data_directory() / "cells";
  for (const char* file : {"simulated.yaml", "hardware-example.yaml"})
    EXPECT_NO_THROW((void)gsv::load_cell_file(dir / file)) << file;
  const gsv::CellConfig real = gsv::load_cell_file(dir / "hardware-example.yaml");
  EXPECT_FALSE(real.simulated());
  EXPECT_NE(real.robot.address, "127.0.0.1");
  std::ifstream in(dir / "hardware-example.yaml");
  std::string line;
  int keys = 0;
  const std::regex key_with_value(R"(^\s*[a-z_]+: *[^ #].*)");
  while (std::getline(in, line)) {
    if (!std::regex_match(line, key_with_value)) continue;
    ++keys;
    EXPECT_NE(line.find(" # "), std::string::npos) << "no comment: " << line;
  }
  EXPECT_GE(keys, 37) << "the example sets every key of the schema but the balance's three";
}

TEST(CellConfig, CameraLocksAndCalibrationAreOptionalAndRoundTrip) {
  EXPECT_FALSE(gsv::builtin_simulated_cell().camera.calibration.has_value());
  const std::string calibrated = std::regex_replace(
      builtin_text(), std::regex("  mm_per_px: 0.1625\n"),
      "  mm_per_px: 0.1625\n  exposure_ms: 12.5\n  white_balance_k: 4500\n  calibration:\n"
      "    mm_per_px: 0.16575\n    rotation_deg: 6.01\n    camera_matrix: [640, 640, 320, 240]\n"
      "    distortion: [-0.2, 0.05, 0, 0, 0]\n    rms_px: 0.07\n    images: 7\n"
      "    calibrated_utc: \"2026-12-20T00:00:00Z\"\n");
  const gsv::CellConfig c = gsv::parse_cell_yaml(calibrated, "c.yaml");
  EXPECT_DOUBLE_EQ(c.camera.exposure_ms, 12.5);
  EXPECT_EQ(c.camera.white_balance_k, 4500);
  ASSERT_TRUE(c.camera.calibration.has_value());
  EXPECT_DOUBLE_EQ(c.camera.calibration->rotation_deg, 6.01);
  EXPECT_DOUBLE_EQ(c.camera.calibration->distortion[0], -0.2);
  EXPECT_EQ(c.camera.calibration->images, 7);
  const gsv::CellConfig back = gsv::parse_cell_yaml(gsv::to_yaml(c), "back.yaml");
  EXPECT_EQ(gsv::to_yaml(back), gsv::to_yaml(c));
  EXPECT_EQ(back.camera.calibration->calibrated_utc, "2026-12-20T00:00:00Z");
  // Checked: a missing coefficient list, an unknown key, a bad lock.
  EXPECT_NE(error_of(std::regex_replace(calibrated, std::regex("    distortion: .*\n"), ""))
                .find("missing key camera.calibration.distortion"),
            std::string::npos);
  EXPECT_NE(error_of(std::regex_replace(calibrated, std::regex("    images: 7\n"),
                                        "    images: 7\n    focus: 3\n"))
                .find("unknown key camera.calibration.focus"),
            std::string::npos);
  EXPECT_NE(error_of(std::regex_replace(calibrated, std::regex("white_balance_k: 4500"),
                                        "white_balance_k: 20"))
                .find("camera.white_balance_k must be in 1000..15000"),
            std::string::npos);
}
