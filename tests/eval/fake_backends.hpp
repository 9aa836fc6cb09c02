#pragma once
// CellBackends for the eval tests: the supervisor's small stand-in cell (tests/supervisor/
// fake_cell.hpp) behind a CellSession, and models that know its physics. Records what the
// bench asked of the backends so tests can check the fresh-world-per-request contract.
#include <fmt/format.h>
#include <unistd.h>

#include <filesystem>
#include <memory>
#include <vector>

#include <gtest/gtest.h>
#include "common/fake_cell.hpp"

#include "granular/common/errors.hpp"
#include "granular/supervisor/session.hpp"

namespace evalfake {

namespace gsv = granular::supervisor;

/// A truth probe that fails the test when read: offered to the decisions of a strategy that
/// must not read the truth.
class FailingTruth : public gsv::TruthProbe {
 public:
  double in_source_mg() const override { return fail("in_source_mg"); }
  double in_scoop_mg() const override { return fail("in_scoop_mg"); }
  double in_target_mg() const override { return fail("in_target_mg"); }

 private:
  static double fail(const char* what) {
    ADD_FAILURE() << "a decision read the world's truth (" << what << ")";
    return 0.0;
  }
};

class FakeSession : public gsv::CellSession {
 public:
  FakeSession(const gsv::CellConfig& c, double source_mg, unsigned seed, bool failing_truth)
      : config_(c), cell_(clock_, source_mg, 2.0, seed), failing_truth_(failing_truth) {}
  granular::Clock& clock() override { return clock_; }
  const gsv::CellConfig& config() const override { return config_; }
  gsv::CellPorts ports() override {
    gsv::CellPorts p = cell_.ports();
    if (failing_truth_) p.truth = &failing_;
    return p;
  }
  gsv::TruthProbe* referee() override { return &cell_; }
  std::vector<std::pair<std::string, std::string>> status() override { return {}; }

 private:
  gsv::CellConfig config_;
  granular::VirtualClock clock_;
  fake::FakeCell cell_;
  FailingTruth failing_;
  bool failing_truth_;
};

struct Backends {
  Backends() {
    b.open_simulated = [this](const gsv::CellConfig& c, const gsv::SimulatedCellOptions& o) {
      if (o.material == "unobtainium") throw granular::UsageError("unknown material unobtainium");
      opened.push_back(o);
      return std::make_unique<FakeSession>(c, o.container_mg, static_cast<unsigned>(o.seed),
                                           failing_truth);
    };
    b.make_models = [this](const granular::store::TrialStore& s, const gsv::CellConfig& c) {
      auto m = std::make_unique<fake::FakeModels>();
      m->refit(s, c.name, c.material.name);
      ++models_made;
      return m;
    };
  }
  gsv::CellBackends b;
  std::vector<gsv::SimulatedCellOptions> opened;
  int models_made = 0;
  /// Sessions offer a truth probe that fails the test when read (ports().truth); the
  /// referee stays the real one.
  bool failing_truth = false;
};

/// A path in the temp directory unique to this process and call; removed (with the WAL
/// files of a store) when the object goes.
struct TempPath {
  explicit TempPath(const std::string& name) {
    static int counter = 0;
    path = std::filesystem::temp_directory_path() /
           fmt::format("granular-eval-test-{}-{}-{}", ::getpid(), counter++, name);
  }
  ~TempPath() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
    std::filesystem::remove_all(path.parent_path() / (path.stem().string() + "-lanes"), ec);
    for (const char* s : {"-wal", "-shm", "-journal"})
      std::filesystem::remove(path.string() + s, ec);
  }
  std::filesystem::path path;
};

}  // namespace evalfake
