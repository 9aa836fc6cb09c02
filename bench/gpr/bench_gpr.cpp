// GPR benchmarks: fit with restarts (n = 100, 1000, 5000), one likelihood + gradient
// evaluation (n = 100, 1000, 5000), predict mean + std per point (one call per point, and
// batches of 100)
// (n = 100, 1000), one inverse solve (n = 100, 1000), one online add (n = 1000); then the
// same operations in scikit-learn on the same data (bench/gpr/sklearn_bench.py, Debian's
// /usr/bin/python3) in the same run, printed as ratios.
//
//   OPENBLAS_NUM_THREADS=1 taskset -c 0 build/host/bench/bench_gpr [--skip-5000]
//       [--starts-5000=N] [--evals-5000=N] [--no-sklearn] [--comparison-json=FILE]
//       [benchmark flags]
//
// Both sides are timed in wall and process CPU time (all threads; on a shared machine the
// CPU time is the fairer one). With OPENBLAS_NUM_THREADS=1 and `taskset -c 0` both run
// single-threaded on the same core (the Python child inherits both); without the variable
// OpenBLAS starts one thread per core on both sides, which spin on a single core.
// Only the operations selected by --benchmark_filter are run in scikit-learn too.
// --comparison-json=FILE writes the comparison table as JSON (operations: name, ours and
// scikit-learn's wall and CPU seconds, per point for the predictions, and their ratios), what
// docs/results/ keeps of a run and `granular results` tables.
#include <benchmark/benchmark.h>

#include <fmt/format.h>
#include <unistd.h>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <random>
#include <string>

#include "granular/gpr/gp_model.hpp"
#include "granular/gpr/inverse_solver.hpp"

namespace {

using namespace granular::gpr;

std::vector<Trial> pour_data(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> angle(30.0, 80.0), accel(0.2, 1.0), inscoop(400.0, 700.0);
  std::normal_distribution<double> noise(0.0, 2.0);
  std::vector<Trial> out;
  for (int i = 0; i < n; ++i) {
    const double a = angle(rng), c = accel(rng), m = inscoop(rng);
    const double f = 0.3 * m * (0.6 + 0.4 * c) / (1.0 + std::exp(-0.15 * (a - 55.0)));
    out.push_back({{a, c, m}, f + noise(rng)});
  }
  return out;
}

struct FitPlan {
  int n, starts, max_evals;
};

struct Setup {
  std::filesystem::path dir;
  std::map<int, std::vector<Trial>> data;
  std::map<int, std::string> csv;
  std::vector<FitPlan> fits;
  std::vector<std::vector<double>> points;
  std::map<std::string, double> lml;  // ours, per fit benchmark
  std::map<std::string, int> evals;   // ours, per fit benchmark
};

Setup& setup() {
  static Setup s;
  return s;
}

ModelChoices sklearn_equivalent() {
  ModelChoices c;  // C * RBF(ARD) + White with normalize_y
  c.kernel = KernelKind::kSquaredExponential;
  c.mean = MeanKind::kZero;
  return c;
}

Hyperparameters fixed_hyperparameters() {
  Hyperparameters h;
  h.signal_variance = 1.0;
  h.length_scales = Eigen::Vector3d(0.8, 1.5, 1.5);
  h.noise_variance = 0.01;
  return h;
}

GpModel fixed_model(int n) {
  const auto& trials = setup().data.at(n);
  ModelStructure st;
  const Hyperparameters h = fixed_hyperparameters();
  return GpModel::from_parts(spec_for_kind("pour"), st, Scaling::from_trials(trials, true), h,
                             trials);
}

class Capture : public benchmark::ConsoleReporter {
 public:
  std::map<std::string, double> seconds, cpu_seconds;
  void ReportRuns(const std::vector<Run>& runs) override {
    for (const auto& r : runs) {
      const double unit = benchmark::GetTimeUnitMultiplier(r.time_unit);
      seconds[r.run_name.function_name] = r.GetAdjustedRealTime() / unit;
      cpu_seconds[r.run_name.function_name] = r.GetAdjustedCPUTime() / unit;
    }
    ConsoleReporter::ReportRuns(runs);
  }
};

constexpr double kInverseTarget = 60.0, kInscoop = 550.0;

InverseRequest inverse_request() {
  InverseRequest r;
  r.target_mg = kInverseTarget;
  r.fixed = {{"inscoop_mg", kInscoop}};
  r.bounds = {{"angle_deg", {30.0, 80.0}}, {"accel", {0.2, 1.0}}};
  return r;
}

std::string run_python(const nlohmann::json& plan) {
  const auto path = setup().dir / "plan.json";
  std::ofstream(path) << plan.dump();
  const std::string cmd =
      "/usr/bin/python3 " GRANULAR_SOURCE_DIR "/bench/gpr/sklearn_bench.py " + path.string();
  FILE* p = popen(cmd.c_str(), "r");
  std::string out;
  char buf[4096];
  while (p != nullptr && std::fgets(buf, sizeof buf, p) != nullptr) out += buf;
  if (p != nullptr) pclose(p);
  return out;
}

}  // namespace

int main(int argc, char** argv) {
  bool skip_5000 = false, no_sklearn = false;
  std::string comparison_json;
  int evals_5000 = 10, starts_5000 = 1;  // n = 5000: one optimisation of <= 10 evaluations
  std::vector<char*> args;
  for (int i = 0; i < argc; ++i) {
    if (std::strcmp(argv[i], "--skip-5000") == 0) {
      skip_5000 = true;
    } else if (std::strcmp(argv[i], "--no-sklearn") == 0) {
      no_sklearn = true;
    } else if (std::strncmp(argv[i], "--evals-5000=", 13) == 0) {
      evals_5000 = std::atoi(argv[i] + 13);
    } else if (std::strncmp(argv[i], "--starts-5000=", 14) == 0) {
      starts_5000 = std::atoi(argv[i] + 14);
    } else if (std::strncmp(argv[i], "--comparison-json=", 18) == 0) {
      comparison_json = argv[i] + 18;
    } else {
      args.push_back(argv[i]);
    }
  }
  int bargc = static_cast<int>(args.size());
  benchmark::Initialize(&bargc, args.data());

  Setup& s = setup();
  s.dir = std::filesystem::temp_directory_path() / ("bench_gpr_" + std::to_string(::getpid()));
  std::filesystem::create_directories(s.dir);
  s.fits = {{100, 4, 300}, {1000, 4, 300}};
  if (!skip_5000) s.fits.push_back({5000, starts_5000, evals_5000});
  for (int n : {100, 1000, 5000}) {
    if (n == 5000 && skip_5000) continue;
    s.data[n] = pour_data(n, 42U + static_cast<unsigned>(n));
    s.csv[n] = (s.dir / fmt::format("pour_{}.csv", n)).string();
    std::ofstream csv(s.csv[n]);
    csv << "angle_deg,accel,inscoop_mg,poured_mg\n";
    for (const auto& t : s.data[n])
      csv << fmt::format("{:.17g},{:.17g},{:.17g},{:.17g}\n", t.inputs[0], t.inputs[1], t.inputs[2],
                         t.outcome_mg);
  }
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ua(30, 80), uc(0.2, 1.0), um(400, 700);
  for (int i = 0; i < 100; ++i) s.points.push_back({ua(rng), uc(rng), um(rng)});

  for (const FitPlan f : s.fits) {
    const std::string name =
        fmt::format("fit/n={}/starts={}/evals<={}", f.n, f.starts, f.max_evals);
    benchmark::RegisterBenchmark(name.c_str(),
                                 [f, name](benchmark::State& st) {
                                   FitOptions o;
                                   o.starts = f.starts;
                                   o.max_evaluations_per_start = f.max_evals;
                                   o.noise = NoiseChoice::kHomoscedastic;
                                   for (auto _ : st) {
                                     GpModel m =
                                         GpModel::fit(spec_for_kind("pour"), setup().data.at(f.n),
                                                      sklearn_equivalent(), o);
                                     setup().lml[name] = m.log_marginal_likelihood();
                                     setup().evals[name] = m.fit_report().evaluations;
                                     benchmark::DoNotOptimize(m);
                                   }
                                 })
        ->Unit(benchmark::kMillisecond)
        ->Iterations(f.n == 100 ? 5 : 1)
        ->UseRealTime()
        ->MeasureProcessCPUTime();
  }
  for (int n : {100, 1000, 5000}) {
    if (n == 5000 && skip_5000) continue;
    // One log marginal likelihood + gradient evaluation (the fit's unit of work) at the
    // fixed hyperparameters of fixed_model(), scikit-learn's kernel theta ordering.
    auto* b = benchmark::RegisterBenchmark(
        fmt::format("lml_gradient/n={}", n).c_str(), [n](benchmark::State& st) {
          const auto& trials = setup().data.at(n);
          const Scaling scaling = Scaling::from_trials(trials, true);
          const ReplicateGroups groups = ReplicateGroups::from_trials(trials, scaling);
          const ModelStructure structure;
          const Eigen::VectorXd theta = pack(structure, fixed_hyperparameters());
          LikelihoodWorkspace ws;
          Eigen::VectorXd grad;
          for (auto _ : st) {
            setup().lml[fmt::format("lml_gradient/n={}", n)] =
                log_marginal_likelihood(structure, groups, theta, &grad, ws);
            benchmark::DoNotOptimize(grad.data());
          }
        });
    b->Unit(benchmark::kMillisecond)->UseRealTime()->MeasureProcessCPUTime();
    if (n == 5000) b->Iterations(1);
  }
  for (int n : {100, 1000}) {
    benchmark::RegisterBenchmark(
        fmt::format("predict_per_point/n={}", n).c_str(),
        [n](benchmark::State& st) {
          const GpModel m = fixed_model(n);
          for (auto _ : st) {
            for (const auto& x : setup().points) benchmark::DoNotOptimize(m.predict(x));
          }
          st.SetItemsProcessed(static_cast<int64_t>(st.iterations()) * 100);
        })
        ->Unit(benchmark::kMicrosecond)
        ->UseRealTime()
        ->MeasureProcessCPUTime();
    benchmark::RegisterBenchmark(
        fmt::format("predict_batch_per_point/n={}", n).c_str(),
        [n](benchmark::State& st) {
          const GpModel m = fixed_model(n);
          for (auto _ : st) benchmark::DoNotOptimize(m.predict_batch(setup().points));
          st.SetItemsProcessed(static_cast<int64_t>(st.iterations()) * 100);
        })
        ->Unit(benchmark::kMicrosecond)
        ->UseRealTime()
        ->MeasureProcessCPUTime();
    benchmark::RegisterBenchmark(fmt::format("inverse/n={}", n).c_str(),
                                 [n](benchmark::State& st) {
                                   const GpModel m = fixed_model(n);
                                   const InverseRequest r = inverse_request();
                                   for (auto _ : st) benchmark::DoNotOptimize(solve_inverse(m, r));
                                 })
        ->Unit(benchmark::kMillisecond)
        ->UseRealTime()
        ->MeasureProcessCPUTime();
  }
  benchmark::RegisterBenchmark("online_add/n=1000",
                               [](benchmark::State& st) {
                                 const GpModel base = fixed_model(1000);
                                 const Trial t{{55.5, 0.55, 555.5}, 60.0};
                                 for (auto _ : st) {
                                   st.PauseTiming();
                                   GpModel m = base;
                                   st.ResumeTiming();
                                   m.add_trial(t);
                                   benchmark::DoNotOptimize(m);
                                 }
                               })
      ->Unit(benchmark::kMicrosecond)
      ->UseRealTime()
      ->MeasureProcessCPUTime();

  Capture capture;
  benchmark::RunSpecifiedBenchmarks(&capture);
  if (no_sklearn) {
    for (const auto& [name, lml] : s.lml)
      std::printf("%s: lml %.4f, %d evaluations\n", name.c_str(), lml, s.evals[name]);
    std::filesystem::remove_all(s.dir);
    return 0;
  }

  // The same operations in scikit-learn: those that ran here.
  nlohmann::json all = nlohmann::json::array();
  for (const FitPlan f : s.fits) {
    all.push_back(
        {{"name", fmt::format("fit/n={}/starts={}/evals<={}", f.n, f.starts, f.max_evals)},
         {"kind", "fit"},
         {"data", s.csv[f.n]},
         {"starts", f.starts},
         {"maxeval", f.max_evals}});
  }
  const InverseRequest r = inverse_request();
  for (int n : {100, 1000, 5000}) {
    if (s.data.count(n) == 0) continue;
    all.push_back({{"name", fmt::format("lml_gradient/n={}", n)},
                   {"kind", "lml"},
                   {"data", s.csv[n]},
                   {"theta", {0.0, std::log(0.8), std::log(1.5), std::log(1.5), std::log(0.01)}},
                   {"reps", n == 100    ? 200
                            : n == 1000 ? 5
                                        : 1}});
  }
  for (int n : {100, 1000}) {
    all.push_back({{"name", fmt::format("predict_per_point/n={}", n)},
                   {"kind", "predict"},
                   {"data", s.csv[n]},
                   {"points", s.points},
                   {"reps", n == 100 ? 5 : 2},
                   {"single", true}});
    all.push_back({{"name", fmt::format("predict_batch_per_point/n={}", n)},
                   {"kind", "predict"},
                   {"data", s.csv[n]},
                   {"points", s.points},
                   {"reps", n == 100 ? 50 : 5},
                   {"single", false}});
    all.push_back({{"name", fmt::format("inverse/n={}", n)},
                   {"kind", "inverse"},
                   {"data", s.csv[n]},
                   {"target", kInverseTarget},
                   {"inscoop", kInscoop},
                   {"lower", {30.0, 0.2}},
                   {"upper", {80.0, 1.0}},
                   {"starts", r.starts}});
  }
  all.push_back({{"name", "online_add/n=1000"}, {"kind", "add"}, {"data", s.csv[1000]}});
  nlohmann::json ops = nlohmann::json::array();
  for (const auto& op : all) {
    if (capture.seconds.count(op["name"].get<std::string>())) ops.push_back(op);
  }
  std::fprintf(stderr, "running the same operations in scikit-learn ...\n");
  const std::string text = run_python({{"ops", ops}});
  nlohmann::json sk;
  try {
    sk = nlohmann::json::parse(text);
  } catch (const std::exception&) {
    std::fprintf(stderr, "scikit-learn side failed: %s\n", text.c_str());
    return 1;
  }
  auto fmt_time = [](double t) {
    return !std::isfinite(t) ? std::string("-")
           : t < 1e-3        ? fmt::format("{:.2f} us", t * 1e6)
           : t < 1.0         ? fmt::format("{:.2f} ms", t * 1e3)
                             : fmt::format("{:.2f} s", t);
  };
  std::printf("\n%-30s %11s %11s %11s %11s %9s %9s\n", "operation", "ours wall", "ours CPU",
              "sk wall", "sk CPU", "sk/ours", "sk/ours");
  std::printf("%-30s %11s %11s %11s %11s %9s %9s\n", "", "", "", "", "", "(wall)", "(CPU)");
  nlohmann::json table = nlohmann::json::array();
  auto number = [](double x) { return std::isfinite(x) ? nlohmann::json(x) : nlohmann::json(); };
  for (const auto& op : ops) {
    const std::string name = op["name"];
    double ours = capture.seconds[name], ours_cpu = capture.cpu_seconds[name];
    const double theirs = sk.contains(name) ? sk[name].get<double>() : std::nan("");
    const double theirs_cpu =
        sk.contains(name + "/cpu") ? sk[name + "/cpu"].get<double>() : std::nan("");
    if (name.rfind("predict_", 0) == 0) {
      ours /= 100.0;
      ours_cpu /= 100.0;
    }
    std::printf("%-30s %11s %11s %11s %11s %8.1fx %8.1fx\n", name.c_str(), fmt_time(ours).c_str(),
                fmt_time(ours_cpu).c_str(), fmt_time(theirs).c_str(), fmt_time(theirs_cpu).c_str(),
                theirs / ours, theirs_cpu / ours_cpu);
    table.push_back({{"name", name},
                     {"ours_wall_s", number(ours)},
                     {"ours_cpu_s", number(ours_cpu)},
                     {"sklearn_wall_s", number(theirs)},
                     {"sklearn_cpu_s", number(theirs_cpu)},
                     {"ratio_wall", number(theirs / ours)},
                     {"ratio_cpu", number(theirs_cpu / ours_cpu)}});
    if (sk.contains(name + "/lml")) {
      std::printf("%-30s %11.3f %11s %11.3f\n", "  log marginal likelihood", s.lml[name], "",
                  sk[name + "/lml"].get<double>());
    }
    if (sk.contains(name + "/evals")) {
      std::printf("%-30s %11d %11s %11d\n", "  likelihood evaluations", s.evals[name], "",
                  sk[name + "/evals"].get<int>());
    }
  }
  std::filesystem::remove_all(s.dir);
  if (!comparison_json.empty()) {
    std::ofstream out(comparison_json);
    out << nlohmann::json{{"operations", table}}.dump(2) << "\n";
    if (!out) {
      std::fprintf(stderr, "cannot write %s\n", comparison_json.c_str());
      return 1;
    }
  }
  return 0;
}
